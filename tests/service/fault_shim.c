// SPDX-License-Identifier: MIT
// A fault-injection shim for the service tests (issue 10, defects 4 and 5), loaded with
// LD_PRELOAD: it fails or stalls the writes of one process to the files whose path matches a
// pattern, as a full or failing disk would, without mount privileges. The file's path is read
// from /proc/self/fd/N at each call, so it follows renames and links.
//
//   WINNOW_FAULT_PATH         fnmatch(3) pattern of the paths hit ("*/.winnowd-*/*.h5.tmp"); unset = off
//   WINNOW_FAULT_ERRNO        ENOSPC (default) or EIO
//   WINNOW_FAULT_AFTER_BYTES  bytes that may still be written to matching paths first (default 0);
//                             the write that crosses the limit is short (as a filling disk's is),
//                             every later one fails
//   WINNOW_FAULT_SWITCH       a file: faults only while it exists (the test removes it = "the disk
//                             has room again"; the byte count starts over when it reappears)
//   WINNOW_FAULT_STALL_MS     instead of failing, the first matching write sleeps this long, after
//                             creating the file WINNOW_FAULT_STALL_MARK (so a test knows the
//                             process is inside the write: to SIGKILL it there, or to start a
//                             second server beside it)
// Hit: write, pwrite, pwrite64, writev, fsync, fdatasync. stdio (spdlog's log) is not hit: glibc
// calls its write internally, not through these symbols.
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <fnmatch.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/uio.h>
#include <time.h>
#include <unistd.h>

static atomic_long written_bytes;
static atomic_int stalled;
static atomic_int switch_was_on;

static int fault_errno(void) {
  const char* name = getenv("WINNOW_FAULT_ERRNO");
  return name != NULL && strcmp(name, "EIO") == 0 ? EIO : ENOSPC;
}

/// 1 when faults are on (WINNOW_FAULT_SWITCH exists, or is unset).
static int switched_on(void) {
  const char* path = getenv("WINNOW_FAULT_SWITCH");
  if (path == NULL || *path == '\0') return 1;
  const int on = access(path, F_OK) == 0;
  if (on && !atomic_exchange(&switch_was_on, 1)) atomic_store(&written_bytes, 0);
  if (!on) atomic_store(&switch_was_on, 0);
  return on;
}

static int matches(int fd) {
  const char* pattern = getenv("WINNOW_FAULT_PATH");
  if (pattern == NULL || *pattern == '\0') return 0;
  char link[64], path[4096];
  snprintf(link, sizeof link, "/proc/self/fd/%d", fd);
  const ssize_t n = readlink(link, path, sizeof path - 1);
  if (n <= 0) return 0;
  path[n] = '\0';
  return fnmatch(pattern, path, 0) == 0;
}

/// The stall mode: the first matching call sleeps; returns 1 when stalling is configured.
static int stall_once(void) {
  const char* ms = getenv("WINNOW_FAULT_STALL_MS");
  if (ms == NULL || *ms == '\0') return 0;
  if (!atomic_exchange(&stalled, 1)) {
    const char* mark = getenv("WINNOW_FAULT_STALL_MARK");
    if (mark != NULL && *mark != '\0') {
      const int fd = open(mark, O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd >= 0) close(fd);
    }
    const long millis = atol(ms);
    struct timespec t = {millis / 1000, (millis % 1000) * 1000000L};
    nanosleep(&t, NULL);
  }
  return 1;
}

/// How many of `count` bytes may be written now: count, fewer (a short write), or -1 (fail).
static ssize_t allowed(int fd, size_t count) {
  if (!matches(fd)) return (ssize_t)count;
  if (stall_once()) return (ssize_t)count;
  if (!switched_on()) return (ssize_t)count;
  const char* after = getenv("WINNOW_FAULT_AFTER_BYTES");
  const long limit = after != NULL ? atol(after) : 0;
  const long before = atomic_fetch_add(&written_bytes, (long)count);
  if (before >= limit) return -1;
  const long left = limit - before;
  return left < (long)count ? (ssize_t)left : (ssize_t)count;
}

#define NEXT(name) ((__typeof__(&name))dlsym(RTLD_NEXT, #name))

ssize_t write(int fd, const void* buffer, size_t count) {
  const ssize_t n = allowed(fd, count);
  if (n < 0 || (n == 0 && count > 0)) return errno = fault_errno(), -1;
  return NEXT(write)(fd, buffer, (size_t)n);
}

ssize_t pwrite(int fd, const void* buffer, size_t count, off_t offset) {
  const ssize_t n = allowed(fd, count);
  if (n < 0 || (n == 0 && count > 0)) return errno = fault_errno(), -1;
  return NEXT(pwrite)(fd, buffer, (size_t)n, offset);
}

ssize_t pwrite64(int fd, const void* buffer, size_t count, off64_t offset) {
  const ssize_t n = allowed(fd, count);
  if (n < 0 || (n == 0 && count > 0)) return errno = fault_errno(), -1;
  return NEXT(pwrite64)(fd, buffer, (size_t)n, offset);
}

ssize_t writev(int fd, const struct iovec* iov, int count) {
  size_t total = 0;
  for (int i = 0; i < count; ++i) total += iov[i].iov_len;
  const ssize_t n = allowed(fd, total);
  if (n < 0 || (size_t)n < total) return errno = fault_errno(), -1;  // no short writev: all or nothing
  return NEXT(writev)(fd, iov, count);
}

/// fsync fails once the byte budget is spent (a disk that took the bytes into its cache and then
/// cannot put them down), with the same switch.
static int sync_fails(int fd) {
  if (!matches(fd) || stall_once() || !switched_on()) return 0;
  const char* after = getenv("WINNOW_FAULT_AFTER_BYTES");
  return atomic_load(&written_bytes) >= (after != NULL ? atol(after) : 0);
}

int fsync(int fd) {
  if (sync_fails(fd)) return errno = fault_errno(), -1;
  return NEXT(fsync)(fd);
}

int fdatasync(int fd) {
  if (sync_fails(fd)) return errno = fault_errno(), -1;
  return NEXT(fdatasync)(fd);
}
