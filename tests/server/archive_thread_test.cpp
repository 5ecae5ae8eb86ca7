// SPDX-License-Identifier: MIT
// ArchiveThread (the one HDF5 thread): a task's value and its exception reach the waiting thread,
// and the exception is owned by the waiter alone once get() has it. The second test is meant for
// the tsan preset: with the std::future of before, the archive thread freed the exception when it
// destroyed its task, after the waiter had read its what() (the tsan tier's report in
// service_fault_archive); ThreadSanitizer reported that as a race. Here the task's captured state
// is destroyed 100 ms after the waiter woke, so the archive thread drops its last reference after
// the waiter is done with the exception, every time.
#include "winnow/server/archive_thread.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>

namespace winnow::server {
namespace {

TEST(ArchiveThread, ReturnsTheTasksValue) {
  ArchiveThread archive;
  EXPECT_EQ(archive.run([] { return std::string("written"); }).get(), "written");
  EXPECT_EQ(archive.run([] { return 6 * 7; }).get(), 42);
}

/// Sleeps in its destructor: the archive thread destroys the task after the waiter has woken.
struct SlowToDestroy {
  SlowToDestroy() = default;
  SlowToDestroy(const SlowToDestroy&) = default;
  SlowToDestroy& operator=(const SlowToDestroy&) = default;
  ~SlowToDestroy() {
    if (armed) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  bool armed = false;
};

TEST(ArchiveThread, ATasksExceptionIsTheWaitersAlone) {
  ArchiveThread archive;
  for (int i = 0; i < 3; ++i) {
    SlowToDestroy slow;
    slow.armed = true;
    std::string message;
    try {
      // A message longer than any small-string buffer: the exception owns heap memory.
      (void)archive.run([slow]() -> std::string {
        (void)slow;
        throw std::runtime_error("HDF5 error writing /archive/job.h5.tmp: H5Fflush failed (No space left on device)");
      }).get();
    } catch (const std::exception& e) {
      message = e.what();
    }
    EXPECT_EQ(message, "HDF5 error writing /archive/job.h5.tmp: H5Fflush failed (No space left on device)");
    slow.armed = false;
  }
  // The archive thread is done with every task (its queue is in order) before the test ends.
  EXPECT_EQ(archive.run([] { return 1; }).get(), 1);
}

}  // namespace
}  // namespace winnow::server
