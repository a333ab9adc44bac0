#include "scenebot/core/child_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace scenebot::core {
namespace {

// What execvp would run; the word itself where no PATH entry has it (execve then fails).
std::string search_path(const std::string& word) {
  if (word.find('/') != std::string::npos) return word;
  const char* path = std::getenv("PATH");
  const std::string dirs = path ? path : "/usr/local/bin:/usr/bin:/bin";
  for (std::size_t begin = 0; begin <= dirs.size();) {
    const std::size_t colon = std::min(dirs.find(':', begin), dirs.size());
    const std::string dir = colon > begin ? dirs.substr(begin, colon - begin) : ".";
    const std::string candidate = dir + "/" + word;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
    begin = colon + 1;
  }
  return word;
}

std::vector<char*> pointers(std::vector<std::string>& words) {
  std::vector<char*> p;
  for (auto& w : words) p.push_back(w.data());
  p.push_back(nullptr);
  return p;
}

}  // namespace

pid_t start(const ChildProcess& child) {
  if (child.command.empty()) throw std::runtime_error("start: an empty command");
  std::map<std::string, std::string> env;
  for (char** e = environ; *e != nullptr; ++e) {
    const char* eq = std::strchr(*e, '=');
    if (eq != nullptr) env[std::string(*e, static_cast<std::size_t>(eq - *e))] = eq + 1;
  }
  for (const auto& [name, value] : child.env) {
    if (value) {
      env[name] = *value;
    } else {
      env.erase(name);
    }
  }
  std::vector<std::string> args = child.command, env_words;
  for (const auto& [name, value] : env) env_words.push_back(name + "=" + value);
  const std::string program = search_path(args[0]);
  const std::string cannot_run = "cannot run " + program + " (not found, or not executable)\n";
  std::vector<char*> argv = pointers(args), envp = pointers(env_words);
  const int flags = O_WRONLY | O_CREAT | (child.truncate_output ? O_TRUNC : O_APPEND);
  const pid_t parent = ::getpid();

  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(child.command[0] + ": fork failed: " + std::strerror(errno));
  if (pid > 0) return pid;
  // the child: async-signal-safe calls only from here
  struct sigaction default_action {};
  default_action.sa_handler = SIG_DFL;
  ::sigaction(SIGINT, &default_action, nullptr);
  ::sigaction(SIGTERM, &default_action, nullptr);
  if (child.own_process_group) ::setpgid(0, 0);
  if (child.stop_with_parent) {
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(1);  // the parent died before the line above
  }
  if (!child.output.empty()) {
    const int fd = ::open(child.output.c_str(), flags, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      ::close(fd);
    }
  }
  ::execve(program.c_str(), argv.data(), envp.data());
  [[maybe_unused]] const auto written = ::write(2, cannot_run.data(), cannot_run.size());
  ::_exit(127);
}

}  // namespace scenebot::core
