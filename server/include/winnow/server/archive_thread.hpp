// SPDX-License-Identifier: MIT
#pragma once
// The one thread that does all HDF5 I/O (HDF5 1.10's C++ API is not thread-safe). Other threads
// hand it work and wait on the future.

#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <mutex>
#include <thread>

namespace winnow::server {

class ArchiveThread {
 public:
  ArchiveThread()
      : m_thread([this](std::stop_token stop) { loop(stop); }) {}
  ArchiveThread(const ArchiveThread&) = delete;
  ArchiveThread& operator=(const ArchiveThread&) = delete;
  ~ArchiveThread() {
    m_thread.request_stop();
    m_ready.notify_all();
  }

  template <class Fn>
  auto run(Fn fn) -> std::future<decltype(fn())> {
    auto task = std::make_shared<std::packaged_task<decltype(fn())()>>(std::move(fn));
    auto future = task->get_future();
    {
      std::lock_guard lock(m_mutex);
      m_tasks.emplace_back([task] { (*task)(); });
    }
    m_ready.notify_one();
    return future;
  }

 private:
  void loop(std::stop_token stop) {
    for (;;) {
      std::function<void()> task;
      {
        std::unique_lock lock(m_mutex);
        m_ready.wait(lock, stop, [&] { return !m_tasks.empty(); });
        if (m_tasks.empty()) return;  // stopped, nothing left
        task = std::move(m_tasks.front());
        m_tasks.pop_front();
      }
      task();
    }
  }

  std::mutex m_mutex;
  std::condition_variable_any m_ready;
  std::deque<std::function<void()>> m_tasks;
  std::jthread m_thread;  // last: starts after the queue exists, stops first
};

}  // namespace winnow::server
