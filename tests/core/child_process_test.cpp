// core::start: a child started from a process whose threads allocate all the while (as a DDS
// participant's do) still runs its program; its environment, output file and failure to run.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include "scenebot/core/child_process.hpp"

namespace {

namespace fs = std::filesystem;
using scenebot::core::ChildProcess;

// The child's wait status, or -1 when it has not ended within 10 s (it is then killed).
int wait_for(pid_t pid) {
  for (int i = 0; i < 1000; ++i) {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return status;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  return -1;
}

std::string text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

fs::path temp_file(const char* name) {
  return fs::temp_directory_path() / (std::string("scenebot_child_") + std::to_string(::getpid()) + "_" + name);
}

TEST(ChildProcess, StartsFromAProcessWhoseThreadsAllocateAllTheWhile) {
  std::atomic<bool> stop{false};
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t) {
    threads.emplace_back([&stop] {
      while (!stop.load()) {
        // small blocks (the allocator's per-thread caches) and large ones (its shared lists)
        std::vector<std::string> words(64, std::string(100, 'x'));
        std::vector<char> block(std::size_t{1} << 20, 'x');
        std::ostringstream out;
        out << words.size() + block.size();
      }
    });
  }
  ChildProcess child;
  child.command = {"sh", "-c", "exit 3"};
  int ended = 0;
  for (int i = 0; i < 100; ++i) {
    const int status = wait_for(scenebot::core::start(child));
    ended += status >= 0 && WIFEXITED(status) && WEXITSTATUS(status) == 3;
  }
  stop = true;
  for (auto& t : threads) t.join();
  EXPECT_EQ(ended, 100) << "every child ran `sh -c 'exit 3'` to its end";
}

TEST(ChildProcess, EnvironmentIsOursWithTheChangesAndOutputGoesToTheFile) {
  const fs::path out = temp_file("env.log");
  ::setenv("SCENEBOT_CHILD_KEPT", "kept", 1);
  ::setenv("SCENEBOT_CHILD_REMOVED", "here", 1);
  ChildProcess child;
  child.command = {"sh", "-c", "echo \"$SCENEBOT_CHILD_KEPT $SCENEBOT_CHILD_SET ${SCENEBOT_CHILD_REMOVED-unset}\""};
  child.env = {{"SCENEBOT_CHILD_SET", "set"}, {"SCENEBOT_CHILD_REMOVED", std::nullopt}};
  child.output = out.string();
  child.truncate_output = true;
  ASSERT_EQ(wait_for(scenebot::core::start(child)), 0);
  ASSERT_EQ(wait_for(scenebot::core::start(child)), 0);
  EXPECT_EQ(text(out), "kept set unset\n") << "truncated: one line after two runs";
  child.truncate_output = false;
  ASSERT_EQ(wait_for(scenebot::core::start(child)), 0);
  EXPECT_EQ(text(out), "kept set unset\nkept set unset\n") << "appended";
  EXPECT_STREQ(::getenv("SCENEBOT_CHILD_REMOVED"), "here") << "our own environment is untouched";
  fs::remove(out);
}

TEST(ChildProcess, AProgramThatCannotRunIsNamedAndExits127) {
  const fs::path out = temp_file("missing.log");
  ChildProcess child;
  child.command = {"scenebot_surely_no_such_program", "--flag"};
  child.output = out.string();
  child.truncate_output = true;
  const int status = wait_for(scenebot::core::start(child));
  ASSERT_TRUE(status >= 0 && WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 127);
  EXPECT_NE(text(out).find("cannot run scenebot_surely_no_such_program (not found, or not executable)"),
            std::string::npos)
      << text(out);
  EXPECT_THROW(scenebot::core::start(ChildProcess{}), std::runtime_error);
  fs::remove(out);
}

}  // namespace
