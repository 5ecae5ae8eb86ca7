// SPDX-License-Identifier: MIT
// A fuzz harness for archive reading (issue 10, "a fuzz harness under ASan/UBSan for the
// decoding paths": archive reading of mutated .h5 files). It writes one valid small archive (a
// curve, straw passes, two snapshots with straws), then for `count` seeded inputs mutates a copy
// and reads it with read_archive (snapshots included) and finished_archive_problem. Each must
// end in a clean std::exception or a result that holds together (curve columns of one length,
// straw offsets rising within the nodes). Under the asan preset (ASan + UBSan) any read past
// a buffer, overflow or bad cast aborts the run. The mutations:
//   flip      1–16 random bytes set to random values
//   truncate  the file cut at a random length
//   dataset   one of the six tables replaced, through the HDF5 API, by one of random rank (1–3),
//             shape (0–4 per dimension, or 2^40 rows unwritten in an unlimited chunked dataset),
//             and type (float64, int32, fixed string)
//   attribute a scalar attribute replaced by an array of 1–4 values, or a number by a string
//   offsets   straw_offsets holding NaN, −1, 1e300, a value past the nodes, or falling values
// The byte flips and cuts are caught by the archive's seal (archive.hpp) before HDF5 parses the
// file; the API mutations are sealed again (a wrong writer's well-formed file), so they reach the
// reader's checks of rank, shape, size and values.
// Usage: archive_fuzz [count = 300] [seed = 1]. Prints what each kind of input gave.
#include "winnow/archive/archive.hpp"

#include <H5Cpp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <map>
#include <random>
#include <string>
#include <unistd.h>
#include <vector>

namespace {

namespace fs = std::filesystem;
using winnow::archive::JobRecord;

JobRecord small_record() {
  JobRecord r;
  r.job_id = "fuzz";
  r.request_json = R"({"preset":"small"})";
  r.crop_json = "{}";
  r.settings_json = "{}";
  for (int i = 0; i <= 40; ++i) {
    r.t_s.push_back(0.05 * i);
    r.fraction.push_back(1.0 - std::exp(-0.5 * r.t_s.back() * r.t_s.back()));
  }
  r.fit.a = 0.5;
  r.fit.b = 2.0;
  winnow::archive::StrawPassRecord pass;
  pass.t_s = 0.4;
  pass.mass_kg = 1e-4;
  r.straw_passed = {pass, pass};
  for (int k = 0; k < 2; ++k) {
    winnow::archive::SnapshotRecord s;
    s.time_s = 0.5 * k;
    s.sphere_positions_m = {{0, 0, 0.01}, {0.01, 0, 0.02}, {0, 0.01, 0.03}};
    s.sphere_radii_m = {0.002, 0.002, 0.002};
    s.straw_nodes_m = {{0, 0, 0.05}, {0.01, 0, 0.05}, {0.02, 0, 0.05}, {0, 0.02, 0.06}, {0.01, 0.02, 0.06}};
    s.straw_offsets = {0, 3, 5};
    r.snapshots.push_back(s);
  }
  return r;
}

std::vector<char> bytes_of(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  const std::string bytes = text.str();
  return {bytes.begin(), bytes.end()};
}
void write_bytes(const fs::path& file, const std::vector<char>& bytes, std::size_t size) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(size));
}

const char* const tables[] = {"/job/fuzz/curve",
                              "/job/fuzz/straw_passed",
                              "/job/fuzz/snapshots/0/sphere_positions",
                              "/job/fuzz/snapshots/1/sphere_radii",
                              "/job/fuzz/snapshots/0/straw_nodes",
                              "/job/fuzz/snapshots/1/straw_offsets"};
const char* const attributes[][2] = {{"/job/fuzz", "wall_s"},    {"/job/fuzz", "seed"},
                                     {"/job/fuzz", "request"},   {"/job/fuzz/fit", "model"},
                                     {"/job/fuzz/fit", "a"},     {"/job/fuzz/snapshots/0", "time_s"},
                                     {"/job/fuzz/fit", "converged"}};

void split(const std::string& path, std::string& parent, std::string& name) {
  const auto slash = path.rfind('/');
  parent = path.substr(0, slash);
  name = path.substr(slash + 1);
}

void replace_dataset(const fs::path& file, std::mt19937_64& rng) {
  H5::H5File h5(file.string(), H5F_ACC_RDWR);
  std::string parent, name;
  split(tables[rng() % std::size(tables)], parent, name);
  H5::Group group = h5.openGroup(parent);
  group.unlink(name);
  const int rank = 1 + static_cast<int>(rng() % 3);
  hsize_t dims[3], max_dims[3], chunk[3];
  const bool huge = rng() % 6 == 0;
  hsize_t count = 1;
  for (int d = 0; d < rank; ++d) {
    dims[d] = rng() % 5;
    max_dims[d] = H5S_UNLIMITED;
    chunk[d] = 1;
    count *= dims[d];
  }
  if (huge) dims[0] = hsize_t{1} << 40;  // never written: a chunked dataset needs no storage
  H5::DSetCreatPropList properties;
  properties.setChunk(rank, chunk);
  const int type = static_cast<int>(rng() % 3);
  const H5::DataType& h5type = type == 0 ? static_cast<const H5::DataType&>(H5::PredType::NATIVE_DOUBLE)
                               : type == 1 ? static_cast<const H5::DataType&>(H5::PredType::NATIVE_INT32)
                                           : static_cast<const H5::DataType&>(H5::StrType(H5::PredType::C_S1, 8));
  H5::DataSet dataset = group.createDataSet(name, h5type, H5::DataSpace(rank, dims, max_dims), properties);
  if (!huge && count > 0) {
    if (type == 0) {
      std::vector<double> values(count);
      for (auto& v : values) v = std::uniform_real_distribution<double>(-10, 10)(rng);
      dataset.write(values.data(), H5::PredType::NATIVE_DOUBLE);
    } else if (type == 1) {
      std::vector<std::int32_t> values(count);
      for (auto& v : values) v = static_cast<std::int32_t>(rng() % 100) - 10;
      dataset.write(values.data(), H5::PredType::NATIVE_INT32);
    }
  }
}

void replace_attribute(const fs::path& file, std::mt19937_64& rng) {
  H5::H5File h5(file.string(), H5F_ACC_RDWR);
  const auto& [where, name] = attributes[rng() % std::size(attributes)];
  H5::Group object = h5.openGroup(where);
  object.removeAttr(name);
  if (rng() % 2 == 0) {
    const hsize_t n = 1 + rng() % 4;
    std::vector<double> values(n, 7.0);
    object.createAttribute(name, H5::PredType::NATIVE_DOUBLE, H5::DataSpace(1, &n))
        .write(H5::PredType::NATIVE_DOUBLE, values.data());
  } else {
    H5::StrType text(H5::PredType::C_S1, 5);
    object.createAttribute(name, text, H5::DataSpace(H5S_SCALAR)).write(text, "hello");
  }
}

void bad_offsets(const fs::path& file, std::mt19937_64& rng) {
  H5::H5File h5(file.string(), H5F_ACC_RDWR);
  H5::Group group = h5.openGroup("/job/fuzz/snapshots/0");
  group.unlink("straw_offsets");
  const double choices[][3] = {{0, NAN, 5}, {0, -1, 5}, {0, 1e300, 5}, {0, 3, 6}, {0, 4, 2}, {0.5, 3, 5}};
  const auto& values = choices[rng() % std::size(choices)];
  const hsize_t dims[2] = {3, 1};
  group.createDataSet("straw_offsets", H5::PredType::NATIVE_DOUBLE, H5::DataSpace(2, dims))
      .write(values, H5::PredType::NATIVE_DOUBLE);
}

/// A result that read_archive returned must hold together.
bool coherent(const JobRecord& r) {
  if (r.t_s.size() != r.fraction.size()) return false;
  for (const auto& s : r.snapshots) {
    for (std::size_t i = 0; i < s.straw_offsets.size(); ++i) {
      if (s.straw_offsets[i] > s.straw_nodes_m.size()) return false;
      if (i > 0 && s.straw_offsets[i] < s.straw_offsets[i - 1]) return false;
    }
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  const int count = argc > 1 ? std::atoi(argv[1]) : 300;
  const std::uint64_t seed = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 1;
  H5::Exception::dontPrint();
  const auto started = std::chrono::steady_clock::now();
  const fs::path dir = fs::temp_directory_path() / ("winnow-archive-fuzz-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const fs::path valid = winnow::archive::write_archive(dir, small_record());
  const std::vector<char> original = bytes_of(valid);
  const fs::path input = dir / "input" / "fuzz.h5";
  fs::create_directories(input.parent_path());
  std::mt19937_64 rng(seed);
  const char* const kinds[] = {"flip", "truncate", "dataset", "attribute", "offsets"};
  std::map<std::string, std::pair<int, int>> tally;  // kind → (rejected, read)
  int incoherent = 0;
  for (int i = 0; i < count; ++i) {
    const std::string kind = kinds[rng() % std::size(kinds)];
    std::vector<char> bytes = original;
    std::size_t size = bytes.size();
    if (kind == "flip") {
      const int flips = 1 + static_cast<int>(rng() % 16);
      for (int f = 0; f < flips; ++f) bytes[rng() % bytes.size()] = static_cast<char>(rng());
    } else if (kind == "truncate") {
      size = rng() % bytes.size();
    }
    write_bytes(input, bytes, size);
    try {
      if (kind == "dataset") replace_dataset(input, rng);
      if (kind == "attribute") replace_attribute(input, rng);
      if (kind == "offsets") bad_offsets(input, rng);
      // A well-formed file of a wrong writer passes the seal, so the reader's own checks are hit.
      if (kind == "dataset" || kind == "attribute" || kind == "offsets") winnow::archive::seal_archive(input);
    } catch (const H5::Exception& e) {
      std::fprintf(stderr, "input %d (%s): cannot make the mutation: %s\n", i, kind.c_str(), e.getDetailMsg().c_str());
      return 2;
    }
    try {
      const JobRecord r = winnow::archive::read_archive(input, true);
      (void)winnow::archive::finished_archive_problem(input, "fuzz");
      if (!coherent(r)) {
        ++incoherent;
        std::fprintf(stderr, "input %d (%s): read back incoherent\n", i, kind.c_str());
      }
      ++tally[kind].second;
    } catch (const std::exception& e) {
      ++tally[kind].first;
      if (std::getenv("WINNOW_FUZZ_VERBOSE") != nullptr) std::fprintf(stderr, "input %d (%s): %s\n", i, kind.c_str(), e.what());
    }
  }
  fs::remove_all(dir);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  std::printf("archive_fuzz: %d inputs, seed %llu, %.1f s\n", count, static_cast<unsigned long long>(seed), seconds);
  for (const auto& [kind, counts] : tally) {
    std::printf("  %-9s %4d rejected with an error, %4d read back\n", kind.c_str(), counts.first, counts.second);
  }
  if (incoherent > 0) {
    std::printf("FAIL: %d input(s) read back incoherent\n", incoherent);
    return 1;
  }
  return 0;
}
