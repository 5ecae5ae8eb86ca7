// SPDX-License-Identifier: MIT
#include "instance_lock.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

namespace winnow::server {

namespace fs = std::filesystem;

namespace {

std::string holder_of(const fs::path& lock_file) {
  std::ifstream in(lock_file);
  std::string line;
  std::getline(in, line);
  return line.empty() ? "another winnowd" : line;
}

}  // namespace

InstanceLock::InstanceLock(const fs::path& journal, const fs::path& log_file, const std::string& owner) {
  struct Target {
    fs::path file;      ///< the file locked
    std::string what;   ///< "journal", "log file"
    fs::path shared;    ///< what two servers would share
    bool write_owner;
  };
  std::vector<Target> targets{{journal.string() + ".lock", "journal", journal, true}};
  if (log_file != "-") targets.push_back({log_file, "log file", log_file, false});
  try {
    for (const auto& target : targets) {
      if (target.file.has_parent_path()) fs::create_directories(target.file.parent_path());
      const int fd = ::open(target.file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | (target.write_owner ? 0 : O_APPEND), 0644);
      if (fd < 0) throw std::runtime_error("cannot open " + target.file.string() + ": " + std::strerror(errno));
      m_fds.push_back(fd);
      if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
        const int error = errno;
        if (error != EWOULDBLOCK) {
          throw std::runtime_error("cannot lock " + target.file.string() + ": " + std::strerror(error));
        }
        const std::string holder = target.write_owner ? holder_of(target.file) : "another winnowd";
        throw std::runtime_error("the " + target.what + " " + fs::absolute(target.shared).string() + " is in use by " +
                                 holder + "; each server needs its own journal and log: give this one its own "
                                 "archive_dir, or its own journal_path and log_file (README \"Faults\")");
      }
      if (target.write_owner) {
        const std::string text = owner + "\n";
        if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, text.data(), text.size(), 0) < 0) {
          // the lock holds all the same; only the note for people is missing
        }
      }
    }
  } catch (...) {
    for (int fd : m_fds) ::close(fd);
    throw;
  }
}

InstanceLock::~InstanceLock() {
  for (int fd : m_fds) ::close(fd);
}

}  // namespace winnow::server
