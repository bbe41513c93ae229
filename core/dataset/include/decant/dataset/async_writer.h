// A SequenceWriter on its own thread: frames are encoded and written while the next one is
// made. Push blocks while max_queue frames wait (the producer slows to the disk's pace rather than
// drop a frame); an error on the writing thread comes back on the next Push or on Finish, and
// nothing is written after it.
#pragma once

#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

#include "decant/dataset/sequence.h"

namespace decant::dataset {

class AsyncSequenceWriter {
 public:
  explicit AsyncSequenceWriter(SequenceWriter* writer, std::size_t max_queue = 3)
      : writer_(writer), max_queue_(max_queue), thread_([this] { Run(); }) {}
  ~AsyncSequenceWriter() {
    {
      std::lock_guard lock(mutex_);
      closing_ = true;
    }
    ready_.notify_all();
    if (thread_.joinable()) thread_.join();
  }

  // `after` (optional) runs on the writing thread once the frame is written: files that belong
  // with the frame (labels, say) are written there too, off the producer's thread.
  void Push(sensors::Frame frame, std::function<void()> after = {}) {
    std::unique_lock lock(mutex_);
    room_.wait(lock, [this] { return queue_.size() < max_queue_ || error_; });
    if (error_) std::rethrow_exception(error_);
    queue_.push_back({std::move(frame), std::move(after)});
    ready_.notify_one();
  }

  void Finish() {
    std::unique_lock lock(mutex_);
    room_.wait(lock, [this] { return (queue_.empty() && !busy_) || error_; });
    if (error_) std::rethrow_exception(error_);
  }

 private:
  void Run() {
    for (;;) {
      Job job;
      {
        std::unique_lock lock(mutex_);
        ready_.wait(lock, [this] { return !queue_.empty() || closing_; });
        if (queue_.empty()) return;
        job = std::move(queue_.front());
        queue_.pop_front();
        busy_ = true;
      }
      // After the first error nothing more is written (the frames after it would only fail
      // with a misleading "frame index" error), and that first error is the one reported.
      bool failed;
      {
        std::lock_guard lock(mutex_);
        failed = error_ != nullptr;
      }
      if (!failed) {
        try {
          writer_->Append(job.frame);
          if (job.after) job.after();
        } catch (...) {
          std::lock_guard lock(mutex_);
          error_ = std::current_exception();
        }
      }
      {
        std::lock_guard lock(mutex_);
        busy_ = false;
      }
      room_.notify_all();
    }
  }

  SequenceWriter* writer_;
  std::size_t max_queue_;
  std::mutex mutex_;
  std::condition_variable ready_;
  std::condition_variable room_;
  struct Job {
    sensors::Frame frame;
    std::function<void()> after;
  };
  std::deque<Job> queue_;
  bool busy_ = false;
  bool closing_ = false;
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace decant::dataset
