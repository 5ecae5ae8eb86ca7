// SPDX-License-Identifier: MIT
#pragma once
// What one server must not share with another (issue 10, defect 8): its journal and its log
// file. Two servers pointed at one archive folder with the default names would both recover,
// requeue and finish each other's jobs from one journal, and interleave one log. InstanceLock
// holds an flock(2) on `<journal>.lock` and on the log file itself for the server's life; a
// second server on either refuses to start, naming the file and the holder (the lock file says
// "pid N, server S"). The kernel drops an flock when its process ends, SIGKILL too, so a crashed
// server never blocks its own restart. flock works between processes of one host (and over NFS
// v4, where Linux maps it onto byte-range locks).

#include <filesystem>
#include <string>
#include <vector>

namespace winnow::server {

class InstanceLock {
 public:
  /// Locks the journal and (unless "-") the log file; throws std::runtime_error naming the file
  /// already held and by whom. `owner` is written into the journal's lock file.
  InstanceLock(const std::filesystem::path& journal, const std::filesystem::path& log_file, const std::string& owner);
  InstanceLock(const InstanceLock&) = delete;
  InstanceLock& operator=(const InstanceLock&) = delete;
  ~InstanceLock();

 private:
  std::vector<int> m_fds;
};

}  // namespace winnow::server
