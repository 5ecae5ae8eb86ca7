// SPDX-License-Identifier: MIT
#pragma once
// What archive.cpp uses of archive_folder.cpp beyond the public header.

#include <filesystem>

namespace winnow::archive::detail {

/// fsync of a file (`open_flags` 0) or a folder (O_DIRECTORY, `what` "folder "); throws
/// std::runtime_error naming the path and errno on failure.
void fsync_path(const std::filesystem::path& path, int open_flags, const char* what);
/// fsync of a written file, checked.
inline void sync_file(const std::filesystem::path& file) { fsync_path(file, 0, ""); }

}  // namespace winnow::archive::detail
