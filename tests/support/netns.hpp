#pragma once
// Hosts for cross-host tests on one machine: network namespaces joined by veth links, each with
// `lo` up and a link-local (169.254.x.y) address the test assigns. Two hosts share one veth pair;
// three or more hang off a bridge in a "switch" namespace of their own. Traffic stays between them
// (no route out, nothing in the root namespace). Everything is removed by the destructor, and
// namespaces a crashed earlier run of the same test left behind are removed by the constructor.
//
//   auto why = Hosts::unavailable();                        // not root, no `ip`, no namespaces
//   if (why) GTEST_SKIP() << *why;
//   Hosts net("split", {"laptop", "robot"}, 24);          // 169.254.24.1, 169.254.24.2
//   Process sim(net.exec("robot", {bin("scenebot-sim")}, {{"SCENEBOT_INTERFACE", net.address("robot")}}));
//   net.set_link("robot", false);                          // cut the robot off
//
// Processes started by exec() run inside the namespace with the same pid (`ip netns exec` execs);
// they are the caller's to stop (Process kills its child when destroyed).

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace scenebot::testing {

class Hosts {
 public:
  /// Why namespaces cannot be made here (not root, no `ip`, `ip netns add` refused), or nothing.
  static std::optional<std::string> unavailable();

  /// Namespaces "sb-TAG-PID-HOST" for each host, host i at 169.254.SUBNET.(i+1)/24 on its link
  /// "sbnet0". TAG: letters, digits and '-' (the test's name). Throws std::runtime_error naming
  /// the `ip` command that failed (after removing what it had made).
  Hosts(std::string tag, std::vector<std::string> hosts, int subnet);
  Hosts(const Hosts&) = delete;
  Hosts& operator=(const Hosts&) = delete;
  ~Hosts();

  /// The namespace of `host` (throws std::out_of_range for an unknown host).
  const std::string& ns(const std::string& host) const;
  /// The host's address on the link, e.g. "169.254.24.2".
  std::string address(const std::string& host) const;
  /// The name of the host's link inside its namespace.
  static constexpr const char* kLink = "sbnet0";

  /// argv for Process: `argv` run inside the host's namespace with `env` added to its environment.
  std::vector<std::string> exec(const std::string& host, const std::vector<std::string>& argv,
                                const std::map<std::string, std::string>& env = {}) const;
  /// Runs a command inside the host's namespace to its end (10 s at most); returns its exit code and
  /// appends its output to `output` when given.
  int run(const std::string& host, const std::vector<std::string>& argv, std::string* output = nullptr) const;
  /// The host's link up or down (`ip link set sbnet0 up|down` in its namespace); throws on failure.
  void set_link(const std::string& host, bool up) const;

 private:
  void teardown() noexcept;
  std::string prefix_;  ///< "sb-TAG-"
  std::vector<std::string> hosts_;
  std::map<std::string, std::string> ns_;
  std::map<std::string, int> index_;
  std::string switch_ns_;  ///< three hosts or more: the bridge's namespace
  int subnet_;
};

/// While alive, the calling thread is in `ns`'s network namespace: sockets it opens and threads it
/// starts (a DDS participant created in the scope) belong to that namespace. Restores the thread's
/// previous namespace when destroyed. Throws std::runtime_error when setns fails.
class InNamespace {
 public:
  explicit InNamespace(const std::string& ns);
  InNamespace(const InNamespace&) = delete;
  InNamespace& operator=(const InNamespace&) = delete;
  ~InNamespace();

 private:
  int previous_fd_ = -1;
};

}  // namespace scenebot::testing
