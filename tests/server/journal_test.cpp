// SPDX-License-Identifier: MIT
// The journal at opening (issue 10, defect 4): a damaged file (garbage, a truncated copy) is
// moved aside whole, with its -wal, and a new journal is made in its place; a sound journal keeps
// its rows and is not moved; an error that is not damage (no file can be made there) throws and
// moves nothing. Damaged while open (its files overwritten under SQLite): the statement that
// reads it throws and sets damaged(); renew() moves it aside and opens a new one; restore()
// writes a held job back as it was.
#include "winnow/server/journal.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <random>
#include <unistd.h>

namespace winnow::server {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("winnow-journal-test-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string contents(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

/// A journal with `n` accepted jobs, closed.
void fill(const fs::path& file, int n) {
  Journal journal(file);
  for (int i = 0; i < n; ++i) {
    JournalEntry e;
    e.job_id = "job-" + std::to_string(i);
    e.request_json = std::string(500, 'x');  // a few pages, so that a cut loses some
    ASSERT_TRUE(journal.accept(e));
  }
}

TEST(Journal, SoundJournalKeepsItsRows) {
  const fs::path dir = fresh_dir("sound");
  fill(dir / "journal.sqlite", 3);
  Journal journal(dir / "journal.sqlite");
  EXPECT_TRUE(journal.moved_aside().empty());
  EXPECT_EQ(journal.all().size(), 3u);
  fs::remove_all(dir);
}

TEST(Journal, GarbageIsMovedAsideWhole) {
  const fs::path dir = fresh_dir("garbage");
  const fs::path file = dir / "journal.sqlite";
  {
    std::mt19937 rng(7);
    std::ofstream out(file, std::ios::binary);
    for (int i = 0; i < 20000; ++i) out.put(static_cast<char>(rng()));
  }
  const std::string garbage = contents(file);
  Journal journal(file);
  ASSERT_FALSE(journal.moved_aside().empty());
  EXPECT_EQ(journal.moved_aside().parent_path(), dir);
  EXPECT_TRUE(journal.moved_aside().filename().string().starts_with("journal.sqlite.corrupt-"));
  EXPECT_EQ(contents(journal.moved_aside()), garbage);  // kept, byte for byte
  EXPECT_NE(journal.damage().find("not a database"), std::string::npos) << journal.damage();
  EXPECT_TRUE(journal.all().empty());  // a new journal, usable
  JournalEntry e;
  e.job_id = "after";
  EXPECT_TRUE(journal.accept(e));
  fs::remove_all(dir);
}

TEST(Journal, TruncatedJournalIsMovedAside) {
  const fs::path dir = fresh_dir("truncated");
  const fs::path file = dir / "journal.sqlite";
  fill(file, 40);
  ASSERT_GT(fs::file_size(file), 3 * 4096u) << "the journal must span pages for the cut to lose some";
  fs::resize_file(file, 2 * 4096 + 100);  // its header still promises every page
  Journal journal(file);
  ASSERT_FALSE(journal.moved_aside().empty()) << "a truncated journal was taken as sound";
  EXPECT_EQ(fs::file_size(journal.moved_aside()), 2 * 4096u + 100);
  EXPECT_TRUE(journal.all().empty());
  fs::remove_all(dir);
}

TEST(Journal, AnErrorThatIsNotDamageMovesNothing) {
  const fs::path dir = fresh_dir("not-damage");
  const fs::path file = dir / "journal.sqlite";
  fs::create_directories(file);  // a folder where the file should be: cannot open, not damaged
  EXPECT_THROW(Journal{file}, JournalError);
  EXPECT_TRUE(fs::is_directory(file));
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_FALSE(entry.path().filename().string().find("corrupt") != std::string::npos) << entry.path();
  }
  fs::remove_all(dir);
}

TEST(Journal, RecordArchivedAddsADoneRowOnce) {
  const fs::path dir = fresh_dir("rebuild");
  Journal journal(dir / "journal.sqlite");
  EXPECT_TRUE(journal.record_archived("a", "{}", "{}", "/x/a.h5", 123));
  EXPECT_FALSE(journal.record_archived("a", "{}", "{}", "/x/a.h5", 456));
  const auto row = journal.find("a");
  ASSERT_TRUE(row);
  EXPECT_EQ(row->state, JobState::done);
  EXPECT_EQ(row->archive_path, "/x/a.h5");
  EXPECT_EQ(row->updated_unix_ns, 123);
  fs::remove_all(dir);
}

TEST(Journal, DamageWhileOpenIsFoundThenRenewed) {
  const fs::path dir = fresh_dir("in-use");
  const fs::path file = dir / "journal.sqlite";
  fill(file, 3);
  Journal journal(file);
  ASSERT_EQ(journal.all().size(), 3u);
  EXPECT_FALSE(journal.damaged());
  std::mt19937 rng(11);
  for (const char* suffix : {"", "-wal", "-shm"}) {  // what another process or a bad disk could do
    const fs::path path = file.string() + suffix;
    if (!fs::exists(path)) continue;
    std::fstream out(path, std::ios::binary | std::ios::in | std::ios::out);
    for (std::uintmax_t i = 0; i < fs::file_size(path); ++i) out.put(static_cast<char>(rng()));
  }
  EXPECT_THROW((void)journal.find("job-1"), JournalError);
  EXPECT_TRUE(journal.damaged()) << "damage read by a statement must be noted";
  const fs::path aside = journal.renew();
  EXPECT_TRUE(fs::exists(aside)) << aside;
  EXPECT_FALSE(journal.damaged());
  EXPECT_TRUE(journal.all().empty());  // new, and usable
  JournalEntry held;
  held.job_id = "held";
  held.state = JobState::running;
  held.attempt = 2;
  held.request_json = "{}";
  EXPECT_TRUE(journal.restore(held));
  EXPECT_FALSE(journal.restore(held)) << "a row that is there already is kept";
  const auto row = journal.find("held");
  ASSERT_TRUE(row);
  EXPECT_EQ(row->state, JobState::running);
  EXPECT_EQ(row->attempt, 2);
  EXPECT_EQ(journal.start_attempt("held"), 3);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace winnow::server
