// A SequenceWriter on threads of its own: frames are encoded and written while the next one is
// made. Push blocks while max_queue frames wait (the producer slows to the disk's pace rather than
// drop a frame); an error on a writing thread comes back on the next Push or on Finish, and
// nothing is written after it.
//
// With more than one encoder, frames are encoded side by side (SequenceWriter::Encode) and put in
// place strictly in the order they were pushed (SequenceWriter::Commit), so the files are the same
// whatever the count. A recording that has the cores to itself (sim record) uses two; the engine,
// whose loop shares them with the detector, one.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "decant/dataset/sequence.h"

namespace decant::dataset {

class AsyncSequenceWriter {
 public:
  explicit AsyncSequenceWriter(SequenceWriter* writer, std::size_t max_queue = 3, int encoders = 1)
      : writer_(writer), max_queue_(max_queue) {
    for (int k = 0; k < (encoders < 1 ? 1 : encoders); ++k)
      threads_.emplace_back([this] { Run(); });
  }
  ~AsyncSequenceWriter() {
    {
      std::lock_guard lock(mutex_);
      closing_ = true;
    }
    ready_.notify_all();
    for (auto& t : threads_)
      t.join();
  }
  AsyncSequenceWriter(const AsyncSequenceWriter&) = delete;
  AsyncSequenceWriter& operator=(const AsyncSequenceWriter&) = delete;

  // `after` (optional) runs on a writing thread once the frame is in place, in push order: files
  // that belong with the frame (labels, say) are written there too, off the producer's thread.
  void Push(sensors::Frame frame, std::function<void()> after = {}) {
    std::unique_lock lock(mutex_);
    room_.wait(lock, [this] { return queue_.size() < max_queue_ || error_; });
    if (error_) std::rethrow_exception(error_);
    queue_.push_back({pushed_, std::move(frame), std::move(after)});
    ++pushed_;  // only once it is queued: Finish waits for every pushed frame
    ready_.notify_one();
  }

  void Finish() {
    std::unique_lock lock(mutex_);
    room_.wait(lock, [this] { return committed_ == pushed_ || error_; });
    if (error_) std::rethrow_exception(error_);
  }

 private:
  struct Job {
    std::uint64_t order = 0;
    sensors::Frame frame;
    std::function<void()> after;
  };

  void Run() {
    for (;;) {
      Job job;
      {
        std::unique_lock lock(mutex_);
        ready_.wait(lock, [this] { return !queue_.empty() || closing_; });
        if (queue_.empty()) return;
        job = std::move(queue_.front());
        queue_.pop_front();
      }
      room_.notify_all();
      // After the first error nothing more is written (the frames after it would only fail
      // with a misleading "frame index" error), and that first error is the one reported.
      SequenceWriter::EncodedFrame encoded;
      std::exception_ptr failure;
      if (!Failed()) {
        try {
          encoded = writer_->Encode(job.frame);
        } catch (...) {
          failure = std::current_exception();
        }
      }
      std::unique_lock lock(mutex_);
      turn_.wait(lock, [&] { return committed_ == job.order; });
      if (failure && !error_) error_ = failure;
      if (!error_) {
        lock.unlock();  // the commit runs alone: the other threads are still encoding or waiting
        try {
          writer_->Commit(encoded);
          if (job.after) job.after();
        } catch (...) {
          failure = std::current_exception();
        }
        lock.lock();
        if (failure && !error_) error_ = failure;
      }
      ++committed_;
      lock.unlock();
      turn_.notify_all();
      room_.notify_all();
    }
  }

  bool Failed() {
    std::lock_guard lock(mutex_);
    return error_ != nullptr;
  }

  SequenceWriter* writer_;
  std::size_t max_queue_;
  std::mutex mutex_;
  std::condition_variable ready_;  // a job is queued, or closing
  std::condition_variable room_;   // the queue shrank, or a job was committed
  std::condition_variable turn_;   // a job was committed: the next may commit
  std::deque<Job> queue_;
  std::uint64_t pushed_ = 0, committed_ = 0;
  bool closing_ = false;
  std::exception_ptr error_;
  std::vector<std::thread> threads_;
};

}  // namespace decant::dataset
