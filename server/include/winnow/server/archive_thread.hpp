// SPDX-License-Identifier: MIT
#pragma once
// The one thread that does all HDF5 I/O (HDF5 1.10's C++ API is not thread-safe). Other threads
// hand it work and wait for its answer (ArchiveAnswer::get).

#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <type_traits>
#include <utility>

namespace winnow::server {

/// The answer of one task run on the archive thread: its value, or its exception rethrown on the
/// thread that calls get(). Not a std::future: a packaged_task keeps the shared state (and the
/// exception in it) on the archive thread until the task object is destroyed there, after the
/// waiter has woken; whichever thread drops the last reference destroys the exception, and the
/// order between them is an atomic reference count inside libstdc++, which ThreadSanitizer does
/// not see. The tsan tier reported that (service_fault_archive: the worker reading the ENOSPC
/// error's what() in WorkerPool::archive, the archive thread freeing its message). Here the task's
/// outcome is moved into the slot under its mutex after the archive thread has left its catch
/// block, so the waiter alone owns the exception from then on (until it is destroyed), and every
/// hand-over is a mutex that ThreadSanitizer sees.
template <class R>
class ArchiveAnswer {
 public:
  struct Slot {
    std::mutex mutex;  ///< guards the three below
    std::condition_variable done;
    bool ready = false;
    std::optional<R> value;
    std::exception_ptr error;
  };
  explicit ArchiveAnswer(std::shared_ptr<Slot> slot) : m_slot(std::move(slot)) {}

  /// Waits for the task; its value, or its exception (once: the answer is taken).
  R get() {
    std::unique_lock lock(m_slot->mutex);
    m_slot->done.wait(lock, [&] { return m_slot->ready; });
    if (m_slot->error) {
      std::exception_ptr error = std::exchange(m_slot->error, nullptr);
      lock.unlock();
      std::rethrow_exception(std::move(error));
    }
    return std::move(*m_slot->value);
  }

 private:
  std::shared_ptr<Slot> m_slot;
};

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
  auto run(Fn fn) -> ArchiveAnswer<std::invoke_result_t<Fn&>> {
    using R = std::invoke_result_t<Fn&>;
    static_assert(!std::is_void_v<R>, "an archive task returns its result");
    auto slot = std::make_shared<typename ArchiveAnswer<R>::Slot>();
    {
      std::lock_guard lock(m_mutex);
      m_tasks.emplace_back([slot, fn = std::move(fn)]() mutable {
        std::optional<R> value;
        std::exception_ptr error;
        try {
          value.emplace(fn());
        } catch (...) {
          error = std::current_exception();
        }
        std::lock_guard answer_lock(slot->mutex);
        slot->value = std::move(value);
        slot->error = std::move(error);
        slot->ready = true;
        slot->done.notify_one();  // under the lock: the waiter cannot leave (and drop the slot) before it
      });
    }
    m_ready.notify_one();
    return ArchiveAnswer<R>(std::move(slot));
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
