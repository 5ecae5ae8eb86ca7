// SPDX-License-Identifier: MIT
// The archive keeps the whole curve summary (both fits, the raw crossing times, the reasons) and
// reads an archive written before the logistic fit was kept with NaN there; it keeps every straw
// that passed the grating with its orientation, in a table whose columns and units it names.
#include "winnow/archive/archive.hpp"
#include "winnow/server/job_runner.hpp"

#include <H5Cpp.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <unistd.h>

namespace winnow::server {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("winnow-archive-test-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

archive::JobRecord curve_record(const std::string& id) {
  archive::JobRecord record;
  record.job_id = id;
  for (int i = 0; i <= 300; ++i) {
    record.t_s.push_back(0.01 * i);
    record.fraction.push_back(1.0 - std::exp(-0.3 * std::pow(record.t_s.back(), 2.0)));
  }
  record.fit = fit_record(record.t_s, record.fraction);
  return record;
}

TEST(Archive, KeepsTheWholeSummary) {
  const fs::path dir = fresh_dir("summary");
  const archive::JobRecord written = curve_record("summary");
  const archive::JobRecord read = archive::read_archive(archive::write_archive(dir, written));
  EXPECT_EQ(read.fit.model, "weibull");
  EXPECT_EQ(read.fit.a, written.fit.a);
  EXPECT_EQ(read.fit.converged, written.fit.converged);
  EXPECT_EQ(read.fit.t50_raw_s, written.fit.t50_raw_s);
  EXPECT_EQ(read.fit.t80_raw_s, written.fit.t80_raw_s);
  EXPECT_EQ(read.fit.t90_raw_s, written.fit.t90_raw_s);
  EXPECT_EQ(read.fit.logistic.model, "logistic");
  EXPECT_EQ(read.fit.logistic.a, written.fit.logistic.a);
  EXPECT_EQ(read.fit.logistic.b, written.fit.logistic.b);
  EXPECT_EQ(read.fit.logistic.r2, written.fit.logistic.r2);
  EXPECT_EQ(read.fit.logistic.converged, written.fit.logistic.converged);
  EXPECT_EQ(read.fit.logistic.message, written.fit.logistic.message);
  fs::remove_all(dir);
}

TEST(Archive, KeepsTheSettlingAndTheBed) {
  const fs::path dir = fresh_dir("bed");
  archive::JobRecord written = curve_record("bed");
  written.settle_s = 0.39;
  written.settle_capped = true;
  written.settle_kinetic_energy_per_body_j = 8.7e-11;
  written.bed_height_m = 0.061;
  written.bed_solid_fraction = 0.13;
  written.bed_kinetic_energy_j = 2.5e-6;
  written.bed_mean_abs_cos_vertical = 0.21;
  written.bed_box_z_m = -0.031;
  const archive::JobRecord read = archive::read_archive(archive::write_archive(dir, written));
  EXPECT_EQ(read.settle_s, written.settle_s);
  EXPECT_TRUE(read.settle_capped);
  EXPECT_EQ(read.settle_kinetic_energy_per_body_j, written.settle_kinetic_energy_per_body_j);
  EXPECT_EQ(read.bed_height_m, written.bed_height_m);
  EXPECT_EQ(read.bed_solid_fraction, written.bed_solid_fraction);
  EXPECT_EQ(read.bed_kinetic_energy_j, written.bed_kinetic_energy_j);
  EXPECT_EQ(read.bed_mean_abs_cos_vertical, written.bed_mean_abs_cos_vertical);
  EXPECT_EQ(read.bed_box_z_m, written.bed_box_z_m);
  {  // an archive written before the bed was kept
    H5::H5File h5(archive::archive_path(dir, "bed").string(), H5F_ACC_RDWR);
    H5::Group job = h5.openGroup("/job/bed");
    for (const char* name : {"settle_s", "settle_capped", "settle_kinetic_energy_per_body_j", "bed_height_m",
                             "bed_solid_fraction", "bed_kinetic_energy_j", "bed_mean_abs_cos_vertical", "bed_box_z_m"}) {
      job.removeAttr(name);
    }
  }
  archive::seal_archive(archive::archive_path(dir, "bed"));  // the change is the test's: sealed again
  const archive::JobRecord older = archive::read_archive(archive::archive_path(dir, "bed"));
  EXPECT_TRUE(std::isfinite(older.fit.a));
  EXPECT_FALSE(older.settle_capped);
  EXPECT_TRUE(std::isnan(older.settle_s));
  EXPECT_TRUE(std::isnan(older.bed_height_m));
  EXPECT_TRUE(std::isnan(older.bed_mean_abs_cos_vertical));
  fs::remove_all(dir);
}

TEST(Archive, KeepsTheStrawsThatPassedWithTheirOrientation) {
  const fs::path dir = fresh_dir("straw");
  archive::JobRecord written = curve_record("straw");
  archive::StrawPassRecord upright;
  upright.t_s = -0.25;
  upright.mass_kg = 6e-5;
  upright.position_m = {0.1, 0.2, -0.07};
  upright.axis = {0.0, 0.0, 1.0};
  upright.tilt_rad = 0.0;
  upright.max_bend_rad = 0.01;
  upright.end_on = true;
  archive::StrawPassRecord leaning = upright;
  leaning.t_s = 1.5;
  leaning.axis = {0.9397, 0.0, 0.3420};
  leaning.tilt_rad = 1.2217;
  leaning.end_on = false;
  written.straw_passed = {upright, leaning, upright};
  written.straw_end_on_max_tilt_rad = 0.9965;
  const fs::path file = archive::write_archive(dir, written);
  const archive::JobRecord read = archive::read_archive(file);
  ASSERT_EQ(read.straw_passed.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& w = written.straw_passed[i];
    const auto& r = read.straw_passed[i];
    EXPECT_EQ(r.t_s, w.t_s);
    EXPECT_EQ(r.mass_kg, w.mass_kg);
    EXPECT_EQ(r.position_m, w.position_m);
    EXPECT_EQ(r.axis, w.axis);
    EXPECT_EQ(r.tilt_rad, w.tilt_rad);
    EXPECT_EQ(r.max_bend_rad, w.max_bend_rad);
    EXPECT_EQ(r.end_on, w.end_on);
  }
  EXPECT_EQ(read.straw_end_on_max_tilt_rad, 0.9965);
  const archive::StrawPassCounts counts = read.straw_pass_counts();
  EXPECT_EQ(counts.passed, 3u);
  EXPECT_EQ(counts.end_on, 2u);
  EXPECT_EQ(counts.tilted, 1u);
  {  // what h5py or h5dump sees: column names and units on the table, the counts on the job
    H5::H5File h5(file.string(), H5F_ACC_RDONLY);
    H5::Group job = h5.openGroup("/job/straw");
    H5::DataSet table = job.openDataSet("straw_passed");
    hsize_t dims[2] = {0, 0};
    table.getSpace().getSimpleExtentDims(dims);
    EXPECT_EQ(dims[0], 3u);
    EXPECT_EQ(dims[1], 11u);
    auto strings = [&](const char* name) {
      H5::Attribute a = table.openAttribute(name);
      hsize_t n = 0;
      a.getSpace().getSimpleExtentDims(&n);
      std::vector<char*> raw(n);
      a.read(a.getStrType(), raw.data());
      std::vector<std::string> out(raw.begin(), raw.end());
      H5::DataSet::vlenReclaim(raw.data(), a.getStrType(), a.getSpace());
      return out;
    };
    EXPECT_EQ(strings("columns"), (std::vector<std::string>{"t", "mass", "x", "y", "z", "axis_x", "axis_y", "axis_z",
                                                             "tilt", "max_bend", "end_on"}));
    EXPECT_EQ(strings("units"), (std::vector<std::string>{"s", "kg", "m", "m", "m", "1", "1", "1", "rad", "rad", "1"}));
    std::uint64_t n = 0;
    job.openAttribute("straw_passed_end_on").read(H5::PredType::NATIVE_UINT64, &n);
    EXPECT_EQ(n, 2u);
    job.openAttribute("straw_passed_tilted").read(H5::PredType::NATIVE_UINT64, &n);
    EXPECT_EQ(n, 1u);
  }
  fs::remove_all(dir);
}

TEST(Archive, OlderStrawTableHasTimeAndMassOnly) {
  // An archive written before the orientation was kept: straw_passed is (m × 2) t, mass, with no
  // attributes. It reads back with NaN orientation, counted as passed but neither end-on nor tilted.
  const fs::path dir = fresh_dir("older-straw");
  const fs::path file = archive::write_archive(dir, curve_record("older-straw"));
  {
    H5::H5File h5(file.string(), H5F_ACC_RDWR);
    H5::Group job = h5.openGroup("/job/older-straw");
    job.unlink("straw_passed");
    const double rows[2][2] = {{0.5, 6e-5}, {0.75, 7e-5}};
    const hsize_t dims[2] = {2, 2};
    job.createDataSet("straw_passed", H5::PredType::NATIVE_DOUBLE, H5::DataSpace(2, dims))
        .write(rows, H5::PredType::NATIVE_DOUBLE);
  }
  archive::seal_archive(file);  // the change is the test's: sealed again
  const archive::JobRecord read = archive::read_archive(file);
  ASSERT_EQ(read.straw_passed.size(), 2u);
  EXPECT_EQ(read.straw_passed[1].t_s, 0.75);
  EXPECT_EQ(read.straw_passed[1].mass_kg, 7e-5);
  EXPECT_TRUE(std::isnan(read.straw_passed[1].tilt_rad));
  EXPECT_TRUE(std::isnan(read.straw_end_on_max_tilt_rad));
  const archive::StrawPassCounts counts = read.straw_pass_counts();
  EXPECT_EQ(counts.passed, 2u);
  EXPECT_EQ(counts.end_on + counts.tilted, 0u);
  fs::remove_all(dir);
}

TEST(Archive, OlderArchiveHasNoLogisticFit) {
  const fs::path dir = fresh_dir("older");
  const fs::path file = archive::write_archive(dir, curve_record("older"));
  {  // what an archive written before the summary holds: no logistic group, no t50/t90_raw
    H5::H5File h5(file.string(), H5F_ACC_RDWR);
    H5::Group fit = h5.openGroup("/job/older/fit");
    fit.unlink("logistic");
    fit.removeAttr("t50_raw_s");
    fit.removeAttr("t90_raw_s");
  }
  archive::seal_archive(file);  // the change is the test's: sealed again
  const archive::JobRecord read = archive::read_archive(file);
  EXPECT_TRUE(std::isfinite(read.fit.a));
  EXPECT_TRUE(std::isnan(read.fit.t50_raw_s));
  EXPECT_EQ(read.fit.logistic.model, "logistic");
  EXPECT_TRUE(std::isnan(read.fit.logistic.a));
  EXPECT_FALSE(read.fit.logistic.converged);
  fs::remove_all(dir);
}

std::vector<std::string> string_list(const H5::H5Object& object, const char* name) {
  H5::Attribute a = object.openAttribute(name);
  hsize_t n = 0;
  a.getSpace().getSimpleExtentDims(&n);
  std::vector<char*> raw(n);
  a.read(a.getStrType(), raw.data());
  std::vector<std::string> out(raw.begin(), raw.end());
  H5::DataSet::vlenReclaim(raw.data(), a.getStrType(), a.getSpace());
  return out;
}

// What h5py or pandas sees: the curve names its columns and units (the CSV header t_s,S), a time
// attribute carries its unit in its name, a boolean is an HDF5 enum FALSE = 0, TRUE = 1 (h5py's
// numpy.bool_). The reader reads both these and the names and 0/1 integers of older archives.
TEST(Archive, AttributesNameTheirUnitsAndBooleansAreBooleans) {
  const fs::path dir = fresh_dir("attributes");
  archive::JobRecord written = curve_record("attributes");
  written.reached_stop_fraction = true;
  written.settle_capped = false;
  ASSERT_TRUE(written.fit.converged);
  const fs::path file = archive::write_archive(dir, written);
  {
    H5::H5File h5(file.string(), H5F_ACC_RDONLY);
    H5::Group job = h5.openGroup("/job/attributes");
    H5::DataSet curve = job.openDataSet("curve");
    EXPECT_EQ(string_list(curve, "columns"), (std::vector<std::string>{"t_s", "S"}));
    EXPECT_EQ(string_list(curve, "units"), (std::vector<std::string>{"s", "1"}));
    H5::Group fit = h5.openGroup("/job/attributes/fit");
    for (H5::Group* g : {&fit}) {
      for (const char* name : {"t50_fit_s", "t80_fit_s", "t90_fit_s", "t50_raw_s", "t80_raw_s", "t90_raw_s"}) {
        EXPECT_TRUE(g->attrExists(name)) << name;
      }
      for (const char* name : {"t50_fit", "t80_fit", "t90_fit", "t50_raw", "t80_raw", "t90_raw"}) {
        EXPECT_FALSE(g->attrExists(name)) << name << ": a time without its unit";
      }
    }
    H5::Group logistic = fit.openGroup("logistic");
    EXPECT_TRUE(logistic.attrExists("t80_fit_s"));
    EXPECT_FALSE(logistic.attrExists("t80_fit"));
    auto expect_boolean = [](const H5::H5Object& object, const char* name, bool value) {
      H5::Attribute a = object.openAttribute(name);
      ASSERT_EQ(a.getTypeClass(), H5T_ENUM) << name;
      H5::EnumType type = a.getEnumType();
      EXPECT_EQ(type.getNmembers(), 2) << name;
      std::int8_t stored = -1;
      type.getMemberValue(0, &stored);
      EXPECT_EQ(type.nameOf(&stored, 16), "FALSE") << name;
      EXPECT_EQ(stored, 0) << name;
      type.getMemberValue(1, &stored);
      EXPECT_EQ(type.nameOf(&stored, 16), "TRUE") << name;
      EXPECT_EQ(stored, 1) << name;
      EXPECT_EQ(type.getSuper().getSize(), 1u) << name << ": int8, as h5py writes numpy.bool_";
      a.read(type, &stored);
      EXPECT_EQ(stored, value ? 1 : 0) << name;
    };
    expect_boolean(fit, "converged", true);
    expect_boolean(job, "reached_stop_fraction", true);
    expect_boolean(job, "settle_capped", false);
  }
  const archive::JobRecord read = archive::read_archive(file);
  EXPECT_TRUE(read.fit.converged);
  EXPECT_TRUE(read.reached_stop_fraction);
  EXPECT_FALSE(read.settle_capped);
  EXPECT_EQ(read.fit.t80_fit_s, written.fit.t80_fit_s);
  EXPECT_EQ(read.fit.t80_raw_s, written.fit.t80_raw_s);
  EXPECT_EQ(read.fit.logistic.t80_fit_s, written.fit.logistic.t80_fit_s);
  {  // an archive written before: times without their unit, booleans as uint64 0/1, a bare curve
    H5::H5File h5(file.string(), H5F_ACC_RDWR);
    H5::Group job = h5.openGroup("/job/attributes");
    H5::Group fit = job.openGroup("fit");
    auto rename_time = [](H5::Group& g, const char* current, const char* older) {
      double value = 0.0;
      g.openAttribute(current).read(H5::PredType::NATIVE_DOUBLE, &value);
      g.removeAttr(current);
      g.createAttribute(older, H5::PredType::NATIVE_DOUBLE, H5::DataSpace(H5S_SCALAR)).write(H5::PredType::NATIVE_DOUBLE, &value);
    };
    auto as_integer = [](H5::Group& g, const char* name, std::uint64_t value) {
      g.removeAttr(name);
      g.createAttribute(name, H5::PredType::NATIVE_UINT64, H5::DataSpace(H5S_SCALAR)).write(H5::PredType::NATIVE_UINT64, &value);
    };
    H5::Group logistic = fit.openGroup("logistic");
    for (H5::Group* g : {&fit, &logistic}) {
      for (const char* t : {"t50_fit", "t80_fit", "t90_fit"}) rename_time(*g, (std::string(t) + "_s").c_str(), t);
      as_integer(*g, "converged", 1);
    }
    for (const char* t : {"t50_raw", "t80_raw", "t90_raw"}) rename_time(fit, (std::string(t) + "_s").c_str(), t);
    as_integer(job, "reached_stop_fraction", 1);
    as_integer(job, "settle_capped", 0);
    H5::DataSet curve = job.openDataSet("curve");
    curve.removeAttr("columns");
    curve.removeAttr("units");
  }
  archive::seal_archive(file);  // the change is the test's: sealed again
  const archive::JobRecord older = archive::read_archive(file);
  EXPECT_TRUE(older.fit.converged);
  EXPECT_TRUE(older.fit.logistic.converged);
  EXPECT_TRUE(older.reached_stop_fraction);
  EXPECT_FALSE(older.settle_capped);
  EXPECT_EQ(older.fit.t50_fit_s, written.fit.t50_fit_s);
  EXPECT_EQ(older.fit.t80_fit_s, written.fit.t80_fit_s);
  EXPECT_EQ(older.fit.t90_raw_s, written.fit.t90_raw_s);
  EXPECT_EQ(older.fit.t80_raw_s, written.fit.t80_raw_s);
  EXPECT_EQ(older.fit.logistic.t80_fit_s, written.fit.logistic.t80_fit_s);
  EXPECT_EQ(older.t_s, written.t_s);
  fs::remove_all(dir);
}

// The XDMF sidecar as ParaView's XDMF reader takes it, checked by an independent reader
// (tests/server/check_xdmf.py: xml.etree and h5py): well-formed, every dataset it names present in
// the .h5 with the dimensions it states, the grain as points and the straw as one polyline per
// straw, each a temporal collection over the snapshots. The experiment's straws all have
// straw_segments + 1 nodes (a Polyline topology); a record whose straws differ (the archive
// allows it) gets a Mixed one.
int check_xdmf(const fs::path& xmf) {
  const std::string command = "/usr/bin/python3 " WINNOW_SOURCE_DIR "/tests/server/check_xdmf.py '" + xmf.string() + "'";
  return std::system(command.c_str());
}

archive::SnapshotRecord snapshot(double time_s, const std::vector<std::size_t>& nodes_per_straw) {
  archive::SnapshotRecord s;
  s.time_s = time_s;
  s.box_z_m = 0.001 * time_s;
  s.sphere_positions_m = {{0.01, 0.02, 0.03}, {0.02, 0.02, 0.03 - time_s}, {0.05, 0.01, 0.02}};
  s.sphere_radii_m = {0.002, 0.0021, 0.0019};
  s.straw_offsets = {0};
  for (std::size_t straw = 0; straw < nodes_per_straw.size(); ++straw) {
    for (std::size_t j = 0; j < nodes_per_straw[straw]; ++j) {
      s.straw_nodes_m.push_back({0.01 * static_cast<double>(j), 0.02 * static_cast<double>(straw), 0.05 - time_s});
    }
    s.straw_offsets.push_back(s.straw_nodes_m.size());
  }
  return s;
}

TEST(Archive, XdmfShowsTheGrainAndTheStrawOverTime) {
  const fs::path dir = fresh_dir("xdmf");
  archive::JobRecord same = curve_record("xdmf-same");
  same.snapshots = {snapshot(0.0, {4, 4}), snapshot(0.5, {4, 4}), snapshot(1.0, {4, 4})};
  archive::write_archive(dir, same);
  EXPECT_EQ(check_xdmf(dir / "xdmf-same.xmf"), 0);
  archive::JobRecord differing = curve_record("xdmf-mixed");
  differing.snapshots = {snapshot(0.25, {3, 2, 5}), snapshot(0.75, {}), snapshot(1.25, {3, 2, 5})};
  archive::write_archive(dir, differing);
  EXPECT_EQ(check_xdmf(dir / "xdmf-mixed.xmf"), 0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace winnow::server
