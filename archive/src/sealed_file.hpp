// SPDX-License-Identifier: MIT
#pragma once
// What the job archive (archive.cpp) and the checkpoint file (checkpoint.cpp) share: an HDF5 file
// with the seal of archive.hpp (a 512-byte user block holding the CRC-32 and size of the rest),
// checked before HDF5 parses a byte, and the errno note of a failed write.

#include <H5Cpp.h>

#include <filesystem>
#include <string>

namespace winnow::archive::detail {

/// A new HDF5 file (1.8 format, whose metadata carries checksums) with room for the seal.
[[nodiscard]] H5::H5File create_sealable_file(const std::filesystem::path& file);
/// Throws std::runtime_error when `file` carries a seal that does not match it ("<what> <file>
/// fails its seal: …"); with `required`, also when it cannot be opened or has no seal.
void check_seal(const std::filesystem::path& file, bool required, const char* what);
/// " (No space left on device)" and the like after a failed write (HDF5's messages do not say
/// why; errno still does just after it), or empty.
[[nodiscard]] std::string io_error_note(int error);

}  // namespace winnow::archive::detail
