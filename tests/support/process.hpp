#pragma once
// Child processes for cross-process tests: start, capture stdout+stderr, wait with a deadline
// (killed past it, so a hung peer fails the test instead of hanging ctest).

#include <chrono>
#include <string>
#include <vector>

namespace scenebot::testing {

class Process {
 public:
  /// Starts argv[0] (a path) with the given arguments; throws std::runtime_error on failure. With
  /// `stdin_pipe`, its standard input is a pipe that write_stdin() feeds (else it is this process's).
  explicit Process(std::vector<std::string> argv, bool stdin_pipe = false);
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;
  ~Process();

  /// Waits for exit; past the timeout the process is killed and -9 returned. Returns the exit code.
  int wait(std::chrono::milliseconds timeout);
  /// Everything the process wrote so far (after wait(): all of it).
  const std::string& output() const { return output_; }
  /// Reads output until `text` appears or the timeout passes.
  bool wait_for_output(const std::string& text, std::chrono::milliseconds timeout);
  void kill_now(int signal);
  /// Writes to the process's standard input (stdin_pipe only); false when it cannot.
  bool write_stdin(const std::string& text);
  /// Closes the standard input pipe: the process reads end of file.
  void close_stdin();
  int pid() const { return pid_; }

 private:
  void pump(int timeout_ms);
  int pid_ = -1;
  int fd_ = -1;
  int stdin_fd_ = -1;
  int status_ = 0;
  bool exited_ = false;
  std::string output_;
};

/// Directory holding the build's executables (the test binary's own directory).
std::string bin_dir();
/// A service executable of the build (build/bin/NAME; test binaries live in build/bin/tests).
inline std::string service_bin(const std::string& name) { return bin_dir() + "/../" + name; }

/// What ctest's ENVIRONMENT gives a cross-process test: its own domain id, the vendor, whether
/// DDS-Security is on (tests/CMakeLists.txt sets SCENEBOT_TEST_DOMAIN/DDS/SECURITY).
int test_domain(int fallback);
std::string test_vendor();  ///< "cyclonedds" when unset
bool test_security();

/// A comma-separated file as rows of cells (metrics.csv and the like; no quoting).
std::vector<std::vector<std::string>> read_csv_cells(const std::string& path);

}  // namespace scenebot::testing
