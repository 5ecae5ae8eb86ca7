// SPDX-License-Identifier: MIT
#include "winnow/server/journal.hpp"

#include "server_support.hpp"

#include <sqlite3.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <ctime>

#include <fcntl.h>
#include <unistd.h>

namespace winnow::server {

namespace {

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

bool is_damage(int code) { return (code & 0xff) == SQLITE_CORRUPT || (code & 0xff) == SQLITE_NOTADB; }

/// A prepared statement, finalised on scope exit. An error that is damage (SQLite read a page
/// that is not what it wrote) also sets `damaged`: the journal was harmed while in use.
class Statement {
 public:
  Statement(sqlite3* db, std::atomic<bool>& damaged, const char* sql) : m_db(db), m_damaged(damaged) {
    if (sqlite3_prepare_v2(db, sql, -1, &m_statement, nullptr) != SQLITE_OK) {
      note_damage();
      throw JournalError(std::string("journal: cannot prepare: ") + sqlite3_errmsg(db));
    }
  }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  ~Statement() { sqlite3_finalize(m_statement); }
  Statement& bind(int i, const std::string& s) {
    sqlite3_bind_text(m_statement, i, s.data(), static_cast<int>(s.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Statement& bind(int i, std::int64_t v) {
    sqlite3_bind_int64(m_statement, i, v);
    return *this;
  }
  /// true while there is a row
  bool step() {
    const int rc = sqlite3_step(m_statement);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    note_damage();
    throw JournalError(std::string("journal: ") + sqlite3_errmsg(m_db));
  }
  std::string text(int column) const {
    const auto* p = sqlite3_column_text(m_statement, column);
    return p ? std::string(reinterpret_cast<const char*>(p)) : std::string();
  }
  std::int64_t integer(int column) const { return sqlite3_column_int64(m_statement, column); }

 private:
  void note_damage() {
    if (m_db != nullptr && is_damage(sqlite3_extended_errcode(m_db))) m_damaged = true;
  }
  sqlite3* m_db;
  std::atomic<bool>& m_damaged;
  sqlite3_stmt* m_statement = nullptr;
};

constexpr const char* select_columns =
    "SELECT job_id, state, priority, owner, request, config, reason, attempt, accepted_ns, updated_ns, "
    "archive_path, seq, crashes FROM jobs";

JournalEntry row(const Statement& s) {
  JournalEntry e;
  e.job_id = s.text(0);
  e.state = parse_job_state(s.text(1)).value_or(JobState::failed);
  e.priority = static_cast<std::int32_t>(s.integer(2));
  e.owner = s.text(3);
  e.request_json = s.text(4);
  e.config_json = s.text(5);
  e.reason = s.text(6);
  e.attempt = static_cast<std::int32_t>(s.integer(7));
  e.accepted_unix_ns = s.integer(8);
  e.updated_unix_ns = s.integer(9);
  e.archive_path = s.text(10);
  e.sequence = static_cast<std::uint64_t>(s.integer(11));
  e.crashes = static_cast<std::int32_t>(s.integer(12));
  return e;
}

}  // namespace

/// A journal SQLite finds damaged (not an I/O error, not a full disk: those leave the file alone).
class JournalDamaged : public JournalError {
 public:
  using JournalError::JournalError;
};

namespace {

std::string utc_stamp() { return utc_now("%Y%m%dT%H%M%SZ"); }  // a file name's: no colons

/// Moves the damaged journal and its -wal and -shm to `<file>.corrupt-<time>[-N]`; returns the
/// new path of the database file. The folder is fsynced: the new journal must not reappear
/// beside a damaged one after power loss.
std::filesystem::path move_aside(const std::filesystem::path& file) {
  namespace fs = std::filesystem;
  const std::string stamp = utc_stamp();
  fs::path aside;
  for (int n = 1;; ++n) {
    aside = file.string() + ".corrupt-" + stamp + (n == 1 ? std::string() : "-" + std::to_string(n));
    if (!fs::exists(aside)) break;
  }
  for (const char* suffix : {"-wal", "-shm"}) {
    const fs::path companion = file.string() + suffix;
    if (fs::exists(companion)) fs::rename(companion, aside.string() + suffix);
  }
  fs::rename(file, aside);
  const fs::path folder = file.has_parent_path() ? file.parent_path() : fs::path(".");
  const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    const int result = ::fsync(fd);
    ::close(fd);
    if (result != 0) throw JournalError("journal: fsync of folder " + folder.string() + " failed: " + std::strerror(errno));
  }
  return aside;
}

}  // namespace

Journal::Journal(const std::filesystem::path& file) : m_file(file) {
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  try {
    open_checked();
  } catch (const JournalDamaged& e) {
    close();
    m_damage = e.what();
    m_moved_aside = move_aside(m_file);
    open_checked();
  }
}

std::filesystem::path Journal::renew() {
  std::lock_guard lock(m_mutex);
  close();
  m_damage = "found damaged while in use";
  m_moved_aside = move_aside(m_file);
  open_checked();
  return m_moved_aside;
}

void Journal::open_checked() {
  if (sqlite3_open_v2(m_file.c_str(), &m_db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                      nullptr) != SQLITE_OK) {
    const std::string message = m_db ? sqlite3_errmsg(m_db) : "out of memory";
    const int code = m_db ? sqlite3_extended_errcode(m_db) : SQLITE_NOMEM;
    close();
    if (is_damage(code)) throw JournalDamaged(message);
    throw JournalError("cannot open journal " + m_file.string() + ": " + message);
  }
  sqlite3_extended_result_codes(m_db, 1);
  sqlite3_busy_timeout(m_db, 5000);
  // quick_check: the b-trees' structure and the file's pages, O(N), without the index contents
  // (integrity_check's slow part). It answers one row "ok", or rows naming each problem; a file
  // that is no database at all fails to prepare (SQLITE_NOTADB).
  {
    sqlite3_stmt* check = nullptr;
    std::string problems;
    int rc = sqlite3_prepare_v2(m_db, "PRAGMA quick_check", -1, &check, nullptr);
    while (rc == SQLITE_OK && (rc = sqlite3_step(check)) == SQLITE_ROW) {
      const auto* text = sqlite3_column_text(check, 0);
      const std::string line = text ? reinterpret_cast<const char*>(text) : "";
      if (line != "ok") problems += (problems.empty() ? "" : "; ") + line;
      rc = SQLITE_OK;
    }
    const int code = sqlite3_extended_errcode(m_db);
    const std::string message = sqlite3_errmsg(m_db);
    sqlite3_finalize(check);
    if (rc != SQLITE_DONE && is_damage(code)) {
      throw JournalDamaged(message);
    }
    if (rc != SQLITE_DONE) throw JournalError("journal " + m_file.string() + ": quick_check: " + message);
    if (!problems.empty()) {
      throw JournalDamaged("quick_check: " + problems.substr(0, 500));
    }
  }
  try {
    // WAL + synchronous=FULL: a committed transaction survives power loss, not only SIGKILL.
    exec("PRAGMA journal_mode=WAL");
    exec("PRAGMA synchronous=FULL");
    exec("CREATE TABLE IF NOT EXISTS jobs (seq INTEGER PRIMARY KEY AUTOINCREMENT, job_id TEXT UNIQUE NOT NULL, "
         "state TEXT NOT NULL, priority INTEGER, owner TEXT, request TEXT, config TEXT, reason TEXT, "
         "attempt INTEGER, accepted_ns INTEGER, updated_ns INTEGER, archive_path TEXT, "
         "crashes INTEGER NOT NULL DEFAULT 0)");
    exec("CREATE TABLE IF NOT EXISTS crop_sets (set_id TEXT PRIMARY KEY, json TEXT NOT NULL)");
    // A journal written before the crash count: add its column (every row 0 crashes so far).
    bool has_crashes = false;
    {
      Statement columns(m_db, m_damaged_in_use, "SELECT name FROM pragma_table_info('jobs')");
      while (columns.step()) has_crashes = has_crashes || columns.text(0) == "crashes";
    }
    if (!has_crashes) exec("ALTER TABLE jobs ADD COLUMN crashes INTEGER NOT NULL DEFAULT 0");
  } catch (const JournalError& e) {
    // quick_check passed, yet the schema cannot be read or made: damaged all the same.
    if (is_damage(sqlite3_extended_errcode(m_db))) throw JournalDamaged(e.what());
    throw;
  }
  m_damaged_in_use = false;  // sound now (a damaged statement of the check above set it)
}

void Journal::close() {
  sqlite3_close(m_db);
  m_db = nullptr;
}

Journal::~Journal() { sqlite3_close(m_db); }

void Journal::exec(const char* sql) {
  char* error = nullptr;
  if (sqlite3_exec(m_db, sql, nullptr, nullptr, &error) != SQLITE_OK) {
    const std::string message = error ? error : "unknown error";
    sqlite3_free(error);
    throw JournalError(std::string("journal: ") + message + " in " + sql);
  }
}

bool Journal::accept(JournalEntry& entry) {
  std::lock_guard lock(m_mutex);
  entry.accepted_unix_ns = entry.updated_unix_ns = now_ns();
  Statement s(m_db, m_damaged_in_use,
              "INSERT OR IGNORE INTO jobs (job_id, state, priority, owner, request, config, reason, attempt, "
              "accepted_ns, updated_ns, archive_path) VALUES (?1, ?7, ?2, ?3, ?4, ?5, '', 0, ?6, ?6, '')");
  s.bind(1, entry.job_id).bind(2, entry.priority).bind(3, entry.owner).bind(4, entry.request_json);
  s.bind(5, entry.config_json).bind(6, entry.accepted_unix_ns).bind(7, std::string(to_string(JobState::queued)));
  s.step();
  if (sqlite3_changes(m_db) == 0) return false;
  entry.state = JobState::queued;
  entry.sequence = static_cast<std::uint64_t>(sqlite3_last_insert_rowid(m_db));
  return true;
}

void Journal::set_state(const std::string& job_id, JobState state, const std::string& reason,
                        const std::string& archive_path) {
  std::lock_guard lock(m_mutex);
  Statement s(m_db, m_damaged_in_use,
              "UPDATE jobs SET state = ?2, reason = ?3, updated_ns = ?4, "
              "archive_path = CASE WHEN ?5 = '' THEN archive_path ELSE ?5 END WHERE job_id = ?1");
  s.bind(1, job_id).bind(2, std::string(to_string(state))).bind(3, reason).bind(4, now_ns()).bind(5, archive_path);
  s.step();
}

std::int32_t Journal::start_attempt(const std::string& job_id) {
  std::lock_guard lock(m_mutex);
  Statement s(m_db, m_damaged_in_use,
              "UPDATE jobs SET state = ?3, attempt = attempt + 1, updated_ns = ?2 WHERE job_id = ?1 "
              "RETURNING attempt");
  s.bind(1, job_id).bind(2, now_ns()).bind(3, std::string(to_string(JobState::running)));
  std::int32_t attempt = 0;
  if (s.step()) attempt = static_cast<std::int32_t>(s.integer(0));
  while (s.step()) {
  }
  return attempt;
}

std::int32_t Journal::note_crash(const std::string& job_id) {
  std::lock_guard lock(m_mutex);
  Statement s(m_db, m_damaged_in_use,
              "UPDATE jobs SET state = ?3, crashes = crashes + 1, updated_ns = ?2 WHERE job_id = ?1 AND state = ?4 "
              "RETURNING crashes");
  s.bind(1, job_id).bind(2, now_ns()).bind(3, std::string(to_string(JobState::queued)));
  s.bind(4, std::string(to_string(JobState::running)));
  std::int32_t crashes = 0;
  if (s.step()) crashes = static_cast<std::int32_t>(s.integer(0));
  while (s.step()) {
  }
  return crashes;
}

std::optional<JournalEntry> Journal::find(const std::string& job_id) {
  std::lock_guard lock(m_mutex);
  Statement s(m_db, m_damaged_in_use, (std::string(select_columns) + " WHERE job_id = ?1").c_str());
  s.bind(1, job_id);
  if (!s.step()) return std::nullopt;
  return row(s);
}

bool Journal::contains(const std::string& job_id) {
  std::lock_guard lock(m_mutex);
  Statement s(m_db, m_damaged_in_use, "SELECT 1 FROM jobs WHERE job_id = ?1");
  s.bind(1, job_id);
  return s.step();
}

std::vector<JournalEntry> Journal::all() {
  std::lock_guard lock(m_mutex);
  Statement s(m_db, m_damaged_in_use, (std::string(select_columns) + " ORDER BY seq").c_str());
  std::vector<JournalEntry> entries;
  while (s.step()) entries.push_back(row(s));
  return entries;
}

bool Journal::restore(const JournalEntry& entry) {
  std::lock_guard lock(m_mutex);
  Statement s(m_db, m_damaged_in_use,
              "INSERT OR IGNORE INTO jobs (job_id, state, priority, owner, request, config, reason, attempt, "
              "accepted_ns, updated_ns, archive_path, crashes) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)");
  s.bind(1, entry.job_id).bind(2, std::string(to_string(entry.state))).bind(3, entry.priority).bind(4, entry.owner);
  s.bind(5, entry.request_json).bind(6, entry.config_json).bind(7, entry.reason).bind(8, entry.attempt);
  const std::int64_t now = now_ns();
  s.bind(9, entry.accepted_unix_ns != 0 ? entry.accepted_unix_ns : now).bind(10, now).bind(11, entry.archive_path).bind(12, entry.crashes);
  s.step();
  return sqlite3_changes(m_db) > 0;
}

bool Journal::record_archived(const std::string& job_id, const std::string& request_json,
                              const std::string& config_json, const std::string& archive_path,
                              std::int64_t finished_unix_ns) {
  std::lock_guard lock(m_mutex);
  Statement s(m_db, m_damaged_in_use,
              "INSERT OR IGNORE INTO jobs (job_id, state, priority, owner, request, config, reason, attempt, "
              "accepted_ns, updated_ns, archive_path) VALUES (?1, ?2, 0, '', ?3, ?4, ?5, 1, ?6, ?6, ?7)");
  s.bind(1, job_id).bind(2, std::string(to_string(JobState::done))).bind(3, request_json).bind(4, config_json);
  s.bind(5, std::string("rebuilt from the archive after the journal was found damaged"));
  s.bind(6, finished_unix_ns).bind(7, archive_path);
  s.step();
  return sqlite3_changes(m_db) > 0;
}

void Journal::put_crop_set(const std::string& set_id, const std::string& json) {
  std::lock_guard lock(m_mutex);
  Statement s(m_db, m_damaged_in_use, "INSERT OR REPLACE INTO crop_sets (set_id, json) VALUES (?1, ?2)");
  s.bind(1, set_id).bind(2, json);
  s.step();
}

std::vector<std::pair<std::string, std::string>> Journal::crop_sets() {
  std::lock_guard lock(m_mutex);
  Statement s(m_db, m_damaged_in_use, "SELECT set_id, json FROM crop_sets ORDER BY set_id");
  std::vector<std::pair<std::string, std::string>> sets;
  while (s.step()) sets.emplace_back(s.text(0), s.text(1));
  return sets;
}

}  // namespace winnow::server
