// SPDX-License-Identifier: MIT
#pragma once
// The queue of accepted jobs: highest priority first, then in order of acceptance. Workers block
// in pop() until a job is there or their stop token is set.

#include <condition_variable>
#include <cstdint>
#include <iterator>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <stop_token>
#include <string>
#include <vector>

namespace winnow::server {

template <class Job>
class JobQueue {
 public:
  struct Entry {
    std::int32_t priority;
    std::uint64_t sequence;
    std::shared_ptr<Job> job;
    bool operator<(const Entry& other) const {
      if (priority != other.priority) return priority > other.priority;
      return sequence < other.sequence;
    }
  };

  void push(std::int32_t priority, std::uint64_t sequence, std::shared_ptr<Job> job) {
    {
      std::lock_guard lock(m_mutex);
      m_entries.insert(Entry{priority, sequence, std::move(job)});
    }
    m_ready.notify_one();
  }

  /// The next job, or null when stop was requested. `on_taken(job)` runs under the queue's lock as
  /// the job leaves it, so nobody sees it neither queued nor taken.
  template <class OnTaken>
  std::shared_ptr<Job> pop(std::stop_token stop, OnTaken&& on_taken) {
    std::unique_lock lock(m_mutex);
    if (!m_ready.wait(lock, stop, [&] { return !m_entries.empty(); }) || stop.stop_requested()) return nullptr;
    auto job = m_entries.begin()->job;
    m_entries.erase(m_entries.begin());
    on_taken(*job);
    return job;
  }
  std::shared_ptr<Job> pop(std::stop_token stop) {
    return pop(stop, [](const Job&) {});
  }

  /// Removes the job with this id; true if it was queued.
  bool remove(const std::string& job_id) {
    std::lock_guard lock(m_mutex);
    for (auto it = m_entries.begin(); it != m_entries.end(); ++it) {
      if (it->job->id == job_id) {
        m_entries.erase(it);
        return true;
      }
    }
    return false;
  }

  /// Takes up to `count` jobs off the back of the queue (the ones that would start last: lowest
  /// priority, accepted last), last first. A job a worker has popped is not in the queue, so it
  /// is never among them.
  std::vector<std::shared_ptr<Job>> take_back(std::size_t count) {
    std::vector<std::shared_ptr<Job>> taken;
    std::lock_guard lock(m_mutex);
    while (taken.size() < count && !m_entries.empty()) {
      auto last = std::prev(m_entries.end());
      taken.push_back(last->job);
      m_entries.erase(last);
    }
    return taken;
  }

  [[nodiscard]] std::size_t size() const {
    std::lock_guard lock(m_mutex);
    return m_entries.size();
  }

 private:
  mutable std::mutex m_mutex;
  std::condition_variable_any m_ready;
  std::set<Entry> m_entries;
};

}  // namespace winnow::server
