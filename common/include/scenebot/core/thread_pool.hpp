#pragma once
// A fixed pool of threads that runs one task over an index range: index i always runs on worker
// i % threads, so per-index state (a random generator, an environment) gives the same results for
// any thread count and any scheduling.

#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace scenebot::core {

class ThreadPool final {
 public:
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const { return static_cast<int>(threads_.size()); }
  /// Runs fn(i) for i in [0, count) and returns when all are done; rethrows the first exception.
  void parallel_for(int count, const std::function<void(int)>& fn);

 private:
  void worker(int index);
  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable start_, done_;
  const std::function<void(int)>* task_ = nullptr;
  int count_ = 0;
  long generation_ = 0;
  int pending_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
};

}  // namespace scenebot::core
