#include "scenebot/core/thread_pool.hpp"

#include <stdexcept>

namespace scenebot::core {

ThreadPool::ThreadPool(int threads) {
  if (threads < 1) throw std::invalid_argument("ThreadPool: at least one thread");
  for (int t = 0; t < threads; ++t) threads_.emplace_back([this, t] { worker(t); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  start_.notify_all();
  for (auto& t : threads_) t.join();
}

void ThreadPool::parallel_for(int count, const std::function<void(int)>& fn) {
  std::unique_lock lock(mutex_);
  task_ = &fn;
  count_ = count;
  error_ = nullptr;
  pending_ = static_cast<int>(threads_.size());
  ++generation_;
  start_.notify_all();
  done_.wait(lock, [this] { return pending_ == 0; });
  task_ = nullptr;
  if (error_) std::rethrow_exception(error_);
}

void ThreadPool::worker(int index) {
  long seen = 0;
  while (true) {
    std::unique_lock lock(mutex_);
    start_.wait(lock, [&] { return stop_ || generation_ != seen; });
    if (stop_) return;
    seen = generation_;
    const std::function<void(int)>& task = *task_;
    const int count = count_, stride = static_cast<int>(threads_.size());
    lock.unlock();
    std::exception_ptr error;
    try {
      for (int i = index; i < count; i += stride) task(i);
    } catch (...) {
      error = std::current_exception();
    }
    lock.lock();
    if (error && !error_) error_ = error;
    if (--pending_ == 0) done_.notify_one();
  }
}

}  // namespace scenebot::core
