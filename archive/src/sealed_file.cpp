// SPDX-License-Identifier: MIT
// The seal of archives and checkpoints (sealed_file.hpp; archive.hpp's seal_archive).
#include "sealed_file.hpp"

#include "winnow/archive/archive.hpp"

#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <utility>
#include <vector>

#include <fcntl.h>
#include <unistd.h>

namespace winnow::archive {

namespace fs = std::filesystem;

namespace {

constexpr hsize_t seal_bytes = 512;  // the smallest user block HDF5 allows
constexpr char seal_magic[] = "winnow-archive-seal ";

/// CRC-32 and size of what follows the user block.
std::pair<std::uint32_t, std::uint64_t> crc_after_seal(int fd, const fs::path& file) {
  uLong crc = crc32(0L, Z_NULL, 0);
  std::uint64_t size = 0;
  std::vector<unsigned char> buffer(1 << 20);
  off_t offset = static_cast<off_t>(seal_bytes);
  for (;;) {
    const ssize_t n = ::pread(fd, buffer.data(), buffer.size(), offset);
    if (n < 0) throw std::runtime_error("cannot read " + file.string() + ": " + std::strerror(errno));
    if (n == 0) break;
    crc = crc32(crc, buffer.data(), static_cast<uInt>(n));
    size += static_cast<std::uint64_t>(n);
    offset += n;
  }
  return {static_cast<std::uint32_t>(crc), size};
}

}  // namespace

namespace detail {

std::string io_error_note(int error) {
  if (error == ENOSPC || error == EIO || error == EDQUOT || error == EROFS) return std::string(" (") + std::strerror(error) + ")";
  return {};
}

void check_seal(const fs::path& file, bool required, const char* what) {
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    if (!required) return;  // HDF5 says why it cannot open it
    throw std::runtime_error("cannot open " + file.string() + ": " + std::strerror(errno));
  }
  char head[seal_bytes + 1] = {};
  const ssize_t n = ::pread(fd, head, seal_bytes, 0);
  if (n < static_cast<ssize_t>(sizeof seal_magic - 1) || std::strncmp(head, seal_magic, sizeof seal_magic - 1) != 0) {
    ::close(fd);
    if (!required) return;
    throw std::runtime_error(file.string() + " has no winnow seal: not a complete file of this program (" +
                             std::to_string(std::max<ssize_t>(n, 0)) + " bytes at its start read)");
  }
  unsigned stored_crc = 0;
  unsigned long long stored_size = 0;
  const bool parsed = std::sscanf(head + sizeof seal_magic - 1, "crc32=%8x size=%llu", &stored_crc, &stored_size) == 2;
  std::pair<std::uint32_t, std::uint64_t> found{};
  try {
    found = crc_after_seal(fd, file);
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
  if (!parsed || found.first != stored_crc || found.second != stored_size) {
    char detail[160];
    std::snprintf(detail, sizeof detail, "sealed crc32=%08x size=%llu, found crc32=%08x size=%llu", stored_crc,
                  stored_size, found.first, static_cast<unsigned long long>(found.second));
    throw std::runtime_error(std::string(what) + " " + file.string() + " fails its seal: damaged or changed after it was written (" +
                             detail + ")");
  }
}

H5::H5File create_sealable_file(const fs::path& file) {
  // The 1.8 file format (superblock v2, object headers v2): its metadata carries checksums, so
  // a flipped byte in a header is an error at open, not a misread (h5py and HDF5 ≥ 1.8 read it).
  H5::FileAccPropList access;
  access.setLibverBounds(H5F_LIBVER_V18, H5F_LIBVER_V110);
  H5::FileCreatPropList creation;
  creation.setUserblock(seal_bytes);  // room for the seal
  return H5::H5File(file.string(), H5F_ACC_TRUNC, creation, access);
}

}  // namespace detail

void seal_archive(const fs::path& file) {
  const int fd = ::open(file.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error("cannot open " + file.string() + " to seal it: " + std::strerror(errno));
  try {
    const auto [crc, size] = crc_after_seal(fd, file);
    char head[seal_bytes] = {};
    std::snprintf(head, sizeof head, "%scrc32=%08x size=%llu\n", seal_magic, crc, static_cast<unsigned long long>(size));
    if (::pwrite(fd, head, seal_bytes, 0) != static_cast<ssize_t>(seal_bytes)) {
      throw std::runtime_error("cannot seal " + file.string() + ": " + std::strerror(errno));
    }
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
}

}  // namespace winnow::archive
