// SPDX-License-Identifier: MIT
// Checkpoint files (archive/checkpoint.hpp): a record goes through a file unchanged, bit for bit;
// the file appears whole or not at all (tmp + rename, no temporary left); and a file that is not
// a complete checkpoint (cut anywhere, a flipped byte, no seal, not HDF5, another layout) is
// refused with an error naming the file and what is wrong, never a crash.
#include "winnow/archive/archive.hpp"
#include "winnow/archive/checkpoint.hpp"

#include <H5Cpp.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <unistd.h>

namespace winnow::archive {
namespace {

namespace fs = std::filesystem;
using engine::StateField;
using engine::StateRecord;

fs::path scratch_dir() { return fs::temp_directory_path() / ("winnow-checkpoint-test-" + std::to_string(::getpid())); }
fs::path scratch(const std::string& name) {
  fs::create_directories(scratch_dir());
  return scratch_dir() / name;
}
// Each test removes its files.
struct Scratch {
  ~Scratch() {
    std::error_code ignored;
    fs::remove_all(scratch_dir(), ignored);
  }
};

StateRecord sample_record() {
  StateRecord r;
  r.put_scalar("engine.time_s", 1.25);
  r.put_scalar<std::uint64_t>("engine.steps", 123456789012ull);
  r.put("engine.spheres.x", std::vector<double>{0.1, -0.2, 3e-300, 1.0 / 3.0, 5.0, -0.0}, 3);
  r.put("engine.spheres.id", std::vector<std::uint32_t>{7, 4294967295u});
  r.put("engine.nodes.fixed", std::vector<std::uint8_t>{0, 1, 0});
  r.put("run.curve", std::vector<double>{}, 2);  // empty fields keep their columns
  return r;
}

std::string read_error(const fs::path& file) {
  try {
    (void)read_checkpoint(file);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "read";
}

TEST(CheckpointFile, ARecordComesBackBitForBit) {
  const Scratch scratch_files;
  const fs::path file = scratch("a.ckpt");
  const StateRecord written = sample_record();
  const auto bytes = write_checkpoint(file, written);
  EXPECT_EQ(bytes, fs::file_size(file));
  EXPECT_FALSE(fs::exists(file.string() + ".tmp"));
  const StateRecord read = read_checkpoint(file);
  ASSERT_EQ(read.fields.size(), written.fields.size());
  for (const StateField& w : written.fields) {
    const StateField* r = read.find(w.name);
    ASSERT_NE(r, nullptr) << w.name;
    EXPECT_EQ(r->columns, w.columns) << w.name;
    EXPECT_EQ(r->values.index(), w.values.index()) << w.name;
    EXPECT_TRUE(r->values == w.values) << w.name;  // -0.0 == 0.0 aside, the bits below
  }
  EXPECT_TRUE(std::signbit(read.get<double>("engine.spheres.x", 3)[5]));
  // A second write replaces the first whole.
  StateRecord again = written;
  again.put_scalar("extra", 2.0);
  write_checkpoint(file, again);
  EXPECT_EQ(read_checkpoint(file).fields.size(), written.fields.size() + 1);
}

TEST(CheckpointFile, ACutOrChangedFileIsRefusedNamingIt) {
  const Scratch scratch_files;
  const fs::path file = scratch("b.ckpt");
  write_checkpoint(file, sample_record());
  std::string bytes;
  {
    std::ifstream in(file, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  const fs::path damaged = scratch("damaged.ckpt");
  auto write = [&](const std::string& content) {
    std::ofstream out(damaged, std::ios::binary | std::ios::trunc);
    out << content;
  };
  // Cut anywhere: inside the seal, just after it, in the middle, one byte short.
  for (std::size_t size : {std::size_t{0}, std::size_t{10}, std::size_t{600}, bytes.size() / 2, bytes.size() - 1}) {
    SCOPED_TRACE(size);
    write(bytes.substr(0, size));
    const std::string error = read_error(damaged);
    EXPECT_NE(error.find(damaged.string()), std::string::npos) << error;
    EXPECT_NE(error.find(size < 20 ? "has no winnow seal" : "fails its seal"), std::string::npos) << error;
  }
  // One byte changed past the seal (a bit rot, or a write cut off in the middle).
  std::string flipped = bytes;
  flipped[bytes.size() - 40] ^= 0x10;
  write(flipped);
  EXPECT_NE(read_error(damaged).find("fails its seal"), std::string::npos);
  // Garbage, and an HDF5 file with its seal wiped.
  write(std::string(4096, 'x'));
  EXPECT_NE(read_error(damaged).find("has no winnow seal"), std::string::npos);
  std::string unsealed = bytes;
  std::memset(unsealed.data(), 0, 512);
  write(unsealed);
  EXPECT_NE(read_error(damaged).find("has no winnow seal"), std::string::npos);
  EXPECT_NE(read_error(scratch("missing.ckpt")).find("cannot open"), std::string::npos);
}

TEST(CheckpointFile, ASealedFileOfAnotherLayoutIsRefusedNamingWhat) {
  const Scratch scratch_files;
  // Sealed HDF5 files as another program might write them: the seal passes, the layout does not.
  auto sealed = [](const std::string& name, auto&& fill) {
    const fs::path file = scratch(name);
    {
      H5::FileCreatPropList creation;
      creation.setUserblock(512);
      H5::H5File h5(file.string(), H5F_ACC_TRUNC, creation);
      fill(h5);
    }
    seal_archive(file);
    return file;
  };
  auto checkpoint_group = [](H5::H5File& h5) {
    H5::Group g = h5.createGroup("checkpoint");
    const H5::StrType text(H5::PredType::C_S1, 17);
    g.createAttribute("format", text, H5::DataSpace(H5S_SCALAR)).write(text, "winnow-checkpoint");
    const std::uint64_t version = 1;
    g.createAttribute("file_version", H5::PredType::NATIVE_UINT64, H5::DataSpace(H5S_SCALAR)).write(H5::PredType::NATIVE_UINT64, &version);
    return g;
  };
  EXPECT_NE(read_error(sealed("job.ckpt", [](H5::H5File& h5) { h5.createGroup("job"); })).find("no /checkpoint group"),
            std::string::npos);
  const fs::path rank3 = sealed("rank3.ckpt", [&](H5::H5File& h5) {
    H5::Group g = checkpoint_group(h5);
    const hsize_t dims[3] = {2, 2, 2};
    const double data[8] = {};
    g.createDataSet("engine.x", H5::PredType::NATIVE_DOUBLE, H5::DataSpace(3, dims)).write(data, H5::PredType::NATIVE_DOUBLE);
  });
  EXPECT_NE(read_error(rank3).find("dataset engine.x: rank 3, expected 2"), std::string::npos) << read_error(rank3);
  const fs::path signed_ints = sealed("signed.ckpt", [&](H5::H5File& h5) {
    H5::Group g = checkpoint_group(h5);
    const hsize_t dims[2] = {2, 1};
    const std::int32_t data[2] = {-1, 2};
    g.createDataSet("engine.id", H5::PredType::NATIVE_INT32, H5::DataSpace(2, dims)).write(data, H5::PredType::NATIVE_INT32);
  });
  EXPECT_NE(read_error(signed_ints).find("dataset engine.id: of HDF5 type class"), std::string::npos) << read_error(signed_ints);
  const fs::path unwritten = sealed("unwritten.ckpt", [&](H5::H5File& h5) {
    H5::Group g = checkpoint_group(h5);
    const hsize_t dims[2] = {1000000, 3};  // claimed, never written: no storage behind it
    g.createDataSet("engine.x", H5::PredType::NATIVE_DOUBLE, H5::DataSpace(2, dims));
  });
  EXPECT_NE(read_error(unwritten).find("values in 0 bytes of storage"), std::string::npos) << read_error(unwritten);
}

}  // namespace
}  // namespace winnow::archive
