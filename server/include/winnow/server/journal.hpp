// SPDX-License-Identifier: MIT
#pragma once
// The job journal (DESIGN §3.4): SQLite in WAL mode, one transaction per state change, so what
// was accepted survives SIGKILL and power loss. A job is accepted when its row is committed.
// Thread-safe (one connection behind a mutex). States are stored by name (job_state.hpp's
// to_string); a name this build does not know reads as failed (a finished job, never run again).
// A journal found damaged when opened (PRAGMA quick_check fails, or SQLite says it is not a
// database) is moved aside, with its -wal and -shm, to `<file>.corrupt-<UTC time>` and a new one
// is made in its place: the server logs both paths and rebuilds what the archive folder knows
// (README "Faults"). An error that is not damage (a full disk, EIO, no permission) throws
// JournalError and touches nothing. Write errors later (SQLITE_FULL, SQLITE_IOERR) throw
// JournalError from the call; the connection stays usable for the next one. Damage found later,
// while in use (SQLITE_CORRUPT, SQLITE_NOTADB: the file changed under SQLite), throws too and
// sets damaged(): the server renews the journal (renew(): moved aside as at opening) and writes
// again what it holds (restore()) and what the archive folder knows.

#include "winnow/server/job_state.hpp"

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

struct sqlite3;

namespace winnow::server {

class JournalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct JournalEntry {
  std::string job_id;
  JobState state = JobState::queued;
  std::int32_t priority = 0;
  std::string owner;
  std::string request_json;   ///< as received
  std::string config_json;    ///< the resolved experiment, every field (config::to_json)
  std::string reason;
  std::int32_t attempt = 0;   ///< runs started so far
  std::int32_t crashes = 0;   ///< runs that ended with the server's death (found running at a start)
  std::int64_t accepted_unix_ns = 0;
  std::int64_t updated_unix_ns = 0;
  std::string archive_path;
  std::uint64_t sequence = 0; ///< accept order
};

class Journal {
 public:
  explicit Journal(const std::filesystem::path& file);
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;
  ~Journal();

  /// Inserts a new job in state queued; false (and nothing written) when the id exists.
  bool accept(JournalEntry& entry);
  void set_state(const std::string& job_id, JobState state, const std::string& reason,
                 const std::string& archive_path = {});
  /// Marks a run as started: state running, attempt + 1; returns the new attempt number.
  std::int32_t start_attempt(const std::string& job_id);
  /// At a start, for a row found running (its run ended with the server's death): crashes + 1
  /// and state queued, in one transaction; returns the new crash count.
  std::int32_t note_crash(const std::string& job_id);
  [[nodiscard]] std::optional<JournalEntry> find(const std::string& job_id);
  [[nodiscard]] bool contains(const std::string& job_id);
  [[nodiscard]] std::vector<JournalEntry> all();

  /// A job found archived (`archive_path`) while rebuilding a journal: a done row, unless the id
  /// is there already (false). `finished_unix_ns`: when it was archived (the file's time).
  bool record_archived(const std::string& job_id, const std::string& request_json, const std::string& config_json,
                       const std::string& archive_path, std::int64_t finished_unix_ns);

  /// Writes a row as it is (state, attempts and crashes included), unless the id is there already
  /// (false): the jobs a server holds, into a journal renewed after damage.
  bool restore(const JournalEntry& entry);
  /// Whether SQLite found the journal damaged since it was opened or renewed.
  [[nodiscard]] bool damaged() const { return m_damaged_in_use; }
  /// Moves the journal aside (with its -wal and -shm) and opens a new, empty one in its place;
  /// returns where the damaged one went (moved_aside()). Throws JournalError when it cannot.
  std::filesystem::path renew();

  /// Where a damaged journal found at opening (or renewed) was moved (and what was wrong with it); empty when
  /// the journal opened sound.
  [[nodiscard]] const std::filesystem::path& moved_aside() const { return m_moved_aside; }
  [[nodiscard]] const std::string& damage() const { return m_damage; }

  void put_crop_set(const std::string& set_id, const std::string& json);
  [[nodiscard]] std::vector<std::pair<std::string, std::string>> crop_sets();

 private:
  void exec(const char* sql);
  /// Opens m_file and checks it; throws JournalDamaged when SQLite finds it damaged.
  void open_checked();
  void close();
  std::filesystem::path m_file;
  std::filesystem::path m_moved_aside;
  std::string m_damage;
  std::mutex m_mutex;
  std::atomic<bool> m_damaged_in_use{false};
  sqlite3* m_db = nullptr;
};

}  // namespace winnow::server
