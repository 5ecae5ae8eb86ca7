// SPDX-License-Identifier: MIT
// The archive against damaged and foreign files (issue 10, defect 5): read_archive refuses a
// dataset of the wrong rank, shape or size and an attribute of more than one value, naming it
// (before, a rank-3 curve wrote past a 2-element array, a rank-1 or 1-column curve was read past
// its end, an array attribute was read through a one-value pointer); finished_archive_problem
// tells a finished archive from garbage, a truncated copy and another job's file; a damaged file
// is moved aside, never over another; and temporaries are removed only when their writer is gone.
#include "winnow/archive/archive.hpp"
#include "winnow/server/job_runner.hpp"

#include <H5Cpp.h>
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

namespace winnow::server {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("winnow-archive-fault-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

archive::JobRecord record_of(const std::string& id) {
  archive::JobRecord record;
  record.job_id = id;
  for (int i = 0; i <= 50; ++i) {
    record.t_s.push_back(0.02 * i);
    record.fraction.push_back(1.0 - std::exp(-std::pow(record.t_s.back(), 2.0)));
  }
  record.fit = fit_record(record.t_s, record.fraction);
  archive::SnapshotRecord s;
  s.sphere_positions_m = {{0, 0, 0}, {1, 1, 1}};
  s.sphere_radii_m = {0.002, 0.002};
  s.straw_nodes_m = {{0, 0, 0}, {0, 0, 1}, {0, 0, 2}};
  s.straw_offsets = {0, 3};
  record.snapshots = {s};
  return record;
}

/// Replaces dataset `path` of `file` by a float64 one of `dims` (rank = dims.size()), filled with 1.
void replace(const fs::path& file, const std::string& path, std::vector<hsize_t> dims, double value = 1.0) {
  {
    H5::H5File h5(file.string(), H5F_ACC_RDWR);
    const auto slash = path.rfind('/');
    H5::Group group = h5.openGroup(path.substr(0, slash));
    group.unlink(path.substr(slash + 1));
    hsize_t n = 1;
    for (hsize_t d : dims) n *= d;
    std::vector<double> values(n, value);
    H5::DataSet d = group.createDataSet(path.substr(slash + 1), H5::PredType::NATIVE_DOUBLE,
                                        H5::DataSpace(static_cast<int>(dims.size()), dims.data()));
    if (n > 0) d.write(values.data(), H5::PredType::NATIVE_DOUBLE);
  }
  archive::seal_archive(file);  // a well-formed file of a wrong writer: it passes the seal
}

std::string read_error(const fs::path& file) {
  try {
    (void)archive::read_archive(file, true);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(ArchiveFaults, WrongRankOrShapeIsRefusedNamingTheDataset) {
  const fs::path dir = fresh_dir("shape");
  const fs::path file = archive::write_archive(dir, record_of("shape"));
  const fs::path copy = dir / "copy.h5";
  struct Case {
    std::string dataset;
    std::vector<hsize_t> dims;
    std::string expected;
  };
  const Case cases[] = {
      {"/job/shape/curve", {51}, "dataset /job/shape/curve: rank 1, expected 2"},
      {"/job/shape/curve", {51, 2, 2}, "dataset /job/shape/curve: rank 3, expected 2"},
      {"/job/shape/curve", {51, 1}, "dataset /job/shape/curve: 51 × 1, expected 2 columns"},
      {"/job/shape/straw_passed", {3, 5}, "dataset /job/shape/straw_passed: 3 × 5, expected 2 or 11 columns"},
      {"/job/shape/straw_passed", {3, 0}, "dataset /job/shape/straw_passed: 3 × 0, expected 2 or 11 columns"},
      {"/job/shape/snapshots/0/sphere_positions", {2, 2}, "dataset /job/shape/snapshots/0/sphere_positions: 2 × 2, expected 3 columns"},
      {"/job/shape/snapshots/0/straw_offsets", {2, 1}, "dataset /job/shape/snapshots/0/straw_offsets: value 1, expected whole numbers rising from 0 to 3"},
  };
  for (const auto& c : cases) {
    fs::copy_file(file, copy, fs::copy_options::overwrite_existing);
    replace(copy, c.dataset, c.dims);
    const std::string error = read_error(copy);
    EXPECT_NE(error.find(c.expected), std::string::npos) << "got: '" << error << "'";
  }
  fs::copy_file(file, copy, fs::copy_options::overwrite_existing);
  replace(copy, "/job/shape/snapshots/0/straw_offsets", {2, 1}, 7.0);  // past the 3 nodes
  EXPECT_NE(read_error(copy).find("straw_offsets: value 7"), std::string::npos) << read_error(copy);
  fs::remove_all(dir);
}

TEST(ArchiveFaults, AbsurdSizeIsRefusedBeforeAllocating) {
  const fs::path dir = fresh_dir("size");
  const fs::path file = archive::write_archive(dir, record_of("size"));
  {
    H5::H5File h5(file.string(), H5F_ACC_RDWR);
    H5::Group job = h5.openGroup("/job/size");
    job.unlink("curve");
    const hsize_t dims[2] = {hsize_t{1} << 40, 2}, max_dims[2] = {H5S_UNLIMITED, 2}, chunk[2] = {1024, 2};
    H5::DSetCreatPropList properties;
    properties.setChunk(2, chunk);
    job.createDataSet("curve", H5::PredType::NATIVE_DOUBLE, H5::DataSpace(2, dims, max_dims), properties);
  }
  archive::seal_archive(file);
  EXPECT_NE(read_error(file).find("dataset /job/size/curve: 1099511627776 × 2 values, more than the 67108864"),
            std::string::npos)
      << read_error(file);
  fs::remove_all(dir);
}

TEST(ArchiveFaults, AttributeOfManyValuesIsRefused) {
  const fs::path dir = fresh_dir("attribute");
  const fs::path file = archive::write_archive(dir, record_of("attribute"));
  {
    H5::H5File h5(file.string(), H5F_ACC_RDWR);
    H5::Group job = h5.openGroup("/job/attribute");
    job.removeAttr("wall_s");
    const hsize_t n = 4;
    const double values[4] = {1, 2, 3, 4};
    job.createAttribute("wall_s", H5::PredType::NATIVE_DOUBLE, H5::DataSpace(1, &n))
        .write(H5::PredType::NATIVE_DOUBLE, values);
  }
  archive::seal_archive(file);
  EXPECT_NE(read_error(file).find("attribute /job/attribute/wall_s: 4 values, expected one"), std::string::npos)
      << read_error(file);
  fs::remove_all(dir);
}

TEST(ArchiveFaults, SealCatchesAFlippedByteAnywhere) {
  // Every byte after the user block is covered: a flip in raw data (which HDF5 would read back
  // as a wrong number) or in the global heap (where HDF5 1.10.8 reads past a buffer) is an error.
  const fs::path dir = fresh_dir("seal");
  const fs::path file = archive::write_archive(dir, record_of("seal"));
  std::string bytes;
  {
    std::ifstream in(file, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    bytes = text.str();
  }
  ASSERT_EQ(bytes.rfind("winnow-archive-seal crc32=", 0), 0u) << "no seal at the start of the file";
  const fs::path copy = dir / "copy.h5";
  for (std::size_t at : {std::size_t{512}, bytes.size() / 3, bytes.size() / 2, bytes.size() - 1}) {
    std::string flipped = bytes;
    flipped[at] = static_cast<char>(flipped[at] ^ 0x20);
    std::ofstream(copy, std::ios::binary | std::ios::trunc).write(flipped.data(), static_cast<std::streamsize>(flipped.size()));
    EXPECT_NE(read_error(copy).find("fails its seal"), std::string::npos) << "flip at " << at << ": " << read_error(copy);
  }
  EXPECT_EQ(read_error(file), "");
  fs::remove_all(dir);
}

TEST(ArchiveFaults, FinishedArchiveProblem) {
  const fs::path dir = fresh_dir("finished");
  const fs::path file = archive::write_archive(dir, record_of("done"));
  EXPECT_EQ(archive::finished_archive_problem(file, "done"), std::nullopt);
  EXPECT_NE(archive::finished_archive_problem(file, "other").value_or("").find("holds job 'done', not 'other'"),
            std::string::npos);
  const fs::path truncated = dir / "truncated.h5";
  {
    std::ifstream in(file, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    const std::string bytes = text.str();
    std::ofstream(truncated, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
  }
  EXPECT_TRUE(archive::finished_archive_problem(truncated, "done").has_value());
  std::ofstream(dir / "garbage.h5") << "not an archive";
  EXPECT_TRUE(archive::finished_archive_problem(dir / "garbage.h5", "garbage").has_value());
  EXPECT_TRUE(archive::finished_archive_problem(dir / "missing.h5", "missing").has_value());
  {
    H5::H5File h5(file.string(), H5F_ACC_RDWR);
    h5.openGroup("/job/done").unlink("fit");
  }
  archive::seal_archive(file);
  EXPECT_TRUE(archive::finished_archive_problem(file, "done").has_value()) << "an archive without a fit counted";
  fs::remove_all(dir);
}

TEST(ArchiveFaults, MoveAsideNeverOverwrites) {
  const fs::path dir = fresh_dir("aside");
  std::ofstream(dir / "x.h5") << "first";
  EXPECT_EQ(archive::move_aside_corrupt(dir, "x"), dir / "corrupt" / "x.h5");
  std::ofstream(dir / "x.h5") << "second";
  EXPECT_EQ(archive::move_aside_corrupt(dir, "x"), dir / "corrupt" / "x.h5.2");
  EXPECT_FALSE(fs::exists(dir / "x.h5"));
  std::ifstream first(dir / "corrupt" / "x.h5");
  std::string text;
  first >> text;
  EXPECT_EQ(text, "first");
  fs::remove_all(dir);
}

TEST(ArchiveFaults, TemporariesAreRemovedOnlyWhenTheirWriterIsGone) {
  const fs::path dir = fresh_dir("temporaries");
  // A live writer (this test holds the lock), a writer that is gone (nobody holds it).
  const archive::TemporaryFolder live(dir, "test");
  std::ofstream(live.path() / "a.h5.tmp") << "live";
  fs::create_directories(dir / ".winnowd-gone00");
  std::ofstream(dir / ".winnowd-gone00" / "lock") << "pid 1";
  std::ofstream(dir / ".winnowd-gone00" / "b.h5.tmp") << "gone";
  std::ofstream(dir / ".c.h5.tmp") << "an older build's, fresh";
  EXPECT_EQ(archive::remove_stale_temporaries(dir), 1u);
  EXPECT_TRUE(fs::exists(live.path() / "a.h5.tmp"));
  EXPECT_FALSE(fs::exists(dir / ".winnowd-gone00"));
  EXPECT_TRUE(fs::exists(dir / ".c.h5.tmp")) << "a fresh temporary without owner may be a live writer's";
  // Its writer writes archives through it and leaves nothing behind.
  const fs::path file = archive::write_archive(dir, record_of("through"), &live);
  EXPECT_EQ(archive::finished_archive_problem(file, "through"), std::nullopt);
  EXPECT_FALSE(fs::exists(live.path() / "through.h5.tmp"));
  EXPECT_THROW((void)archive::write_archive(dir, record_of("through"), &live), archive::ArchiveExists);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace winnow::server
