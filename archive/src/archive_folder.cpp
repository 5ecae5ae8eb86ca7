// SPDX-License-Identifier: MIT
// The archive folder's files around the HDF5 writing of archive.cpp: how long a job id may be,
// durable renames (fsync of a file and of its folder), moving a damaged archive aside, and the
// locked per-writer temporary folders with the cleaning of those whose writer is gone.
#include "winnow/archive/archive.hpp"

#include "archive_folder.hpp"

#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

namespace winnow::archive {

namespace fs = std::filesystem;

namespace detail {

void fsync_path(const fs::path& path, int open_flags, const char* what) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | open_flags);
  if (fd < 0) throw std::runtime_error(std::string("cannot open ") + what + path.string() + " to fsync it: " + std::strerror(errno));
  const int result = ::fsync(fd);
  const int error = errno;
  ::close(fd);
  if (result != 0) throw std::runtime_error(std::string("fsync of ") + what + path.string() + " failed: " + std::strerror(error));
}

}  // namespace detail

std::size_t max_job_id_bytes(const fs::path& dir) {
  // A folder not made yet will be made on the file system of its nearest existing parent.
  fs::path existing = fs::absolute(dir);
  std::error_code error;
  while (!fs::exists(existing, error) && existing.has_parent_path() && existing != existing.parent_path()) {
    existing = existing.parent_path();
  }
  const long name_max = pathconf(existing.c_str(), _PC_NAME_MAX);
  const std::size_t longest_name = name_max > 0 ? static_cast<std::size_t>(name_max) : 255;
  return longest_name > file_name_overhead_bytes ? longest_name - file_name_overhead_bytes : 0;
}

fs::path move_aside_corrupt(const fs::path& dir, const std::string& job_id) {
  const fs::path from = archive_path(dir, job_id);
  const fs::path folder = dir / "corrupt";
  fs::create_directories(folder);
  for (int n = 1; n <= 99; ++n) {
    std::string name = job_id + ".h5";
    if (n > 1) name.append(".").append(std::to_string(n));
    const fs::path to = folder / name;
    // link + unlink, not rename: a rename would replace a file already there.
    if (::link(from.c_str(), to.c_str()) == 0) {
      if (::unlink(from.c_str()) != 0) {
        throw std::runtime_error("cannot remove " + from.string() + " after moving it aside: " + std::strerror(errno));
      }
      sync_folder(folder);
      sync_folder(dir);
      return to;
    }
    if (errno != EEXIST) {
      throw std::runtime_error("cannot move " + from.string() + " aside to " + to.string() + ": " + std::strerror(errno));
    }
  }
  throw std::runtime_error("cannot move " + from.string() + " aside: " + folder.string() + " holds 99 of them already");
}

void sync_folder(const fs::path& dir) { detail::fsync_path(dir, O_DIRECTORY, "folder "); }

namespace {
constexpr const char* temporary_prefix = ".winnowd-";
}

TemporaryFolder::TemporaryFolder(const fs::path& dir, const std::string& owner) {
  fs::create_directories(dir);
  std::string name = (dir / (std::string(temporary_prefix) + "XXXXXX")).string();
  if (::mkdtemp(name.data()) == nullptr) {
    throw std::runtime_error("cannot make a temporary folder in " + dir.string() + ": " + std::strerror(errno));
  }
  m_path = name;
  // Locked before it is named `lock`: a cleaner opens only `lock`, and finds it held.
  const fs::path fresh = m_path / "lock.new";
  m_lock_fd = ::open(fresh.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (m_lock_fd < 0 || ::flock(m_lock_fd, LOCK_EX | LOCK_NB) != 0) {
    const std::string why = std::strerror(errno);
    if (m_lock_fd >= 0) ::close(m_lock_fd);
    std::error_code ignored;
    fs::remove_all(m_path, ignored);
    throw std::runtime_error("cannot lock the temporary folder " + m_path.string() + ": " + why);
  }
  const std::string text = owner + "\n";
  (void)!::write(m_lock_fd, text.data(), text.size());
  fs::rename(fresh, m_path / "lock");
}

TemporaryFolder::~TemporaryFolder() {
  std::error_code ignored;
  fs::remove_all(m_path, ignored);  // while still locked: no cleaner races us
  if (m_lock_fd >= 0) ::close(m_lock_fd);
}

std::size_t remove_stale_temporaries(const fs::path& dir) {
  std::size_t removed = 0;
  std::error_code error;
  const auto now = fs::file_time_type::clock::now();
  for (const auto& entry : fs::directory_iterator(dir, error)) {
    const std::string name = entry.path().filename().string();
    if (name.starts_with(temporary_prefix) && entry.is_directory(error)) {
      const fs::path lock = entry.path() / "lock";
      const int fd = ::open(lock.c_str(), O_RDWR | O_CLOEXEC);
      if (fd < 0) {
        // No lock yet: being made this instant, or its maker died in between (then it is old).
        if (now - fs::last_write_time(entry.path(), error) > std::chrono::hours(1)) fs::remove_all(entry.path(), error);
        continue;
      }
      if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {  // nobody holds it: its owner is gone
        for (const auto& file : fs::directory_iterator(entry.path(), error)) {
          if (file.path().filename().string().ends_with(".tmp")) ++removed;
        }
        fs::remove_all(entry.path(), error);
      }
      ::close(fd);
      continue;
    }
    // A temporary of a build before the folders (".<id>.h5.tmp"): ownerless, so only an old one.
    if (name.size() > 8 && name.front() == '.' && name.ends_with(".h5.tmp") &&
        now - fs::last_write_time(entry.path(), error) > std::chrono::hours(1)) {
      fs::remove(entry.path(), error);
      ++removed;
    }
  }
  if (removed > 0) {
    try {
      sync_folder(dir);
    } catch (const std::exception&) {
      // removed or not, nothing was lost: the next start removes what reappears
    }
  }
  return removed;
}

}  // namespace winnow::archive
