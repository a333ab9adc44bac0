#pragma once
// Starting a program from a process that has threads (a DDS participant's, a thread pool's). A
// thread may hold a lock at the fork (the allocator's, ASan's, stdio's) that no one releases in the
// child, so everything the child needs is built before the fork and the child calls only
// async-signal-safe functions until execve.

#include <sys/types.h>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace scenebot::core {

struct ChildProcess {
  std::vector<std::string> command;  ///< command[0] is searched in PATH when it has no '/'
  /// Over this process's environment: a value sets the variable, nullopt removes it.
  std::map<std::string, std::optional<std::string>> env;
  std::string output;              ///< the file stdout and stderr go to ("": this process's)
  bool truncate_output = false;    ///< start the file empty (default: append)
  bool own_process_group = false;  ///< a signal to -pid reaches the child's own children too
  bool stop_with_parent = false;   ///< SIGTERM to the child when this process dies (even by SIGKILL)
};

/// Forks and execs; the child starts with the default SIGINT and SIGTERM actions. Where the program
/// cannot be run the child writes "cannot run PROGRAM" to its output and exits 127.
/// Throws std::runtime_error when fork fails or the command is empty.
pid_t start(const ChildProcess& child);

}  // namespace scenebot::core
