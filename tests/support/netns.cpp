#include "netns.hpp"

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "process.hpp"

namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace scenebot::testing {
namespace {

const char* ip_binary() {
  for (const char* p : {"/usr/sbin/ip", "/sbin/ip", "/usr/bin/ip", "/bin/ip"}) {
    if (::access(p, X_OK) == 0) return p;
  }
  return nullptr;
}

// An `ip` command to its end: exit code, output appended.
int ip(const std::vector<std::string>& args, std::string* output = nullptr) {
  std::vector<std::string> argv{ip_binary()};
  argv.insert(argv.end(), args.begin(), args.end());
  Process p(argv);
  const int rc = p.wait(10s);
  if (output != nullptr) *output += p.output();
  return rc;
}

std::string joined(const std::vector<std::string>& args) {
  std::string s = "ip";
  for (const auto& a : args) s += " " + a;
  return s;
}

void ip_or_throw(const std::vector<std::string>& args) {
  std::string out;
  if (ip(args, &out) != 0) throw std::runtime_error("`" + joined(args) + "` failed: " + out);
}

// SIGKILL to every process still in namespace `name` (what a test started there and did not stop:
// a service a killed launcher left behind would live on in a namespace no one can reach).
void kill_inside(const std::string& name) {
  std::string out;
  if (ip({"netns", "pids", name}, &out) != 0) return;
  std::istringstream pids(out);
  for (long pid; pids >> pid;) {
    if (pid > 1 && pid != ::getpid()) ::kill(static_cast<pid_t>(pid), SIGKILL);
  }
}

}  // namespace

std::optional<std::string> Hosts::unavailable() {
  if (::geteuid() != 0) return "network namespaces need root (ip netns add); this test runs as uid " + std::to_string(::geteuid());
  if (ip_binary() == nullptr) return "no `ip` (iproute2) on this machine";
  const std::string probe = "sb-probe-" + std::to_string(::getpid());
  std::string out;
  if (ip({"netns", "add", probe}, &out) != 0) return "cannot make a network namespace here: `ip netns add` said: " + out;
  ip({"netns", "del", probe});
  return std::nullopt;
}

Hosts::Hosts(std::string tag, std::vector<std::string> hosts, int subnet)
    : prefix_("sb-" + tag + "-"), hosts_(std::move(hosts)), subnet_(subnet) {
  if (hosts_.size() < 2) throw std::invalid_argument("Hosts: at least two hosts");
  if (subnet_ < 1 || subnet_ > 254) throw std::invalid_argument("Hosts: subnet outside 1..254 (169.254.SUBNET.x)");
  if (tag.empty() || tag.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-") != std::string::npos) {
    throw std::invalid_argument("Hosts: tag '" + tag + "': letters, digits and '-' only");
  }
  // what a killed earlier run of this test left: namespaces of this tag whose pid is gone
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator("/run/netns", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix_, 0) != 0) continue;
    const int pid = std::atoi(name.c_str() + prefix_.size());
    if (pid > 0 && pid != ::getpid() && ::kill(pid, 0) != 0) {
      kill_inside(name);
      ip({"netns", "del", name});
    }
  }
  const std::string own = prefix_ + std::to_string(::getpid()) + "-";
  try {
    for (std::size_t i = 0; i < hosts_.size(); ++i) {
      const std::string name = own + hosts_[i];
      ip_or_throw({"netns", "add", name});
      ns_[hosts_[i]] = name;
      index_[hosts_[i]] = static_cast<int>(i);
      ip_or_throw({"-n", name, "link", "set", "lo", "up"});
    }
    if (hosts_.size() == 2) {
      // one veth pair, one end in each namespace (never in the root namespace)
      ip_or_throw({"link", "add", kLink, "netns", ns_[hosts_[0]], "type", "veth", "peer", "name", kLink, "netns", ns_[hosts_[1]]});
    } else {
      switch_ns_ = own + "switch";
      ip_or_throw({"netns", "add", switch_ns_});
      ip_or_throw({"-n", switch_ns_, "link", "add", "br0", "type", "bridge"});
      ip_or_throw({"-n", switch_ns_, "link", "set", "br0", "up"});
      for (std::size_t i = 0; i < hosts_.size(); ++i) {
        const std::string port = "port" + std::to_string(i);
        ip_or_throw({"link", "add", kLink, "netns", ns_[hosts_[i]], "type", "veth", "peer", "name", port, "netns", switch_ns_});
        ip_or_throw({"-n", switch_ns_, "link", "set", port, "master", "br0"});
        ip_or_throw({"-n", switch_ns_, "link", "set", port, "up"});
      }
    }
    for (const auto& h : hosts_) {
      ip_or_throw({"-n", ns_[h], "addr", "add", address(h) + "/24", "dev", kLink});
      ip_or_throw({"-n", ns_[h], "link", "set", kLink, "up"});
      // as on a real machine, a default route: Fast DDS's sends fail without one ("network is
      // unreachable", eProsima/Fast-DDS#167); it leads only to the other namespaces
      ip_or_throw({"-n", ns_[h], "route", "add", "default", "dev", kLink});
    }
  } catch (...) {
    teardown();
    throw;
  }
}

Hosts::~Hosts() { teardown(); }

void Hosts::teardown() noexcept {
  try {
    // deleting a namespace deletes its veth ends (and so their peers)
    for (const auto& [host, name] : ns_) {
      kill_inside(name);
      ip({"netns", "del", name});
    }
    if (!switch_ns_.empty()) ip({"netns", "del", switch_ns_});
  } catch (...) {
  }
  ns_.clear();
  switch_ns_.clear();
}

const std::string& Hosts::ns(const std::string& host) const { return ns_.at(host); }

std::string Hosts::address(const std::string& host) const {
  return "169.254." + std::to_string(subnet_) + "." + std::to_string(index_.at(host) + 1);
}

std::vector<std::string> Hosts::exec(const std::string& host, const std::vector<std::string>& argv,
                                     const std::map<std::string, std::string>& env) const {
  std::vector<std::string> out{ip_binary(), "netns", "exec", ns(host), "/usr/bin/env"};
  for (const auto& [k, v] : env) out.push_back(k + "=" + v);
  out.insert(out.end(), argv.begin(), argv.end());
  return out;
}

int Hosts::run(const std::string& host, const std::vector<std::string>& argv, std::string* output) const {
  Process p(exec(host, argv));
  const int rc = p.wait(10s);
  if (output != nullptr) *output += p.output();
  return rc;
}

void Hosts::set_link(const std::string& host, bool up) const {
  ip_or_throw({"-n", ns(host), "link", "set", kLink, up ? "up" : "down"});
  // a link going down takes its routes with it; up brings back only the subnet's
  if (up) ip({"-n", ns(host), "route", "replace", "default", "dev", kLink});
}

InNamespace::InNamespace(const std::string& ns) {
  previous_fd_ = ::open("/proc/thread-self/ns/net", O_RDONLY | O_CLOEXEC);
  if (previous_fd_ < 0) throw std::runtime_error("cannot open /proc/thread-self/ns/net");
  const std::string path = "/run/netns/" + ns;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0 || ::setns(fd, CLONE_NEWNET) != 0) {
    if (fd >= 0) ::close(fd);
    ::close(previous_fd_);
    throw std::runtime_error("cannot enter network namespace " + path);
  }
  ::close(fd);
}

InNamespace::~InNamespace() {
  if (::setns(previous_fd_, CLONE_NEWNET) != 0) std::abort();  // a thread left in a test namespace
  ::close(previous_fd_);
}

}  // namespace scenebot::testing
