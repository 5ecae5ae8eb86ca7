// SPDX-License-Identifier: MIT
// The archive keeps the whole curve summary (both fits, the raw crossing times, the reasons) and
// reads an archive written before the logistic fit was kept with NaN there.
#include "winnow/archive/archive.hpp"
#include "winnow/server/job_runner.hpp"

#include <H5Cpp.h>
#include <gtest/gtest.h>

#include <cmath>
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
  const archive::JobRecord older = archive::read_archive(archive::archive_path(dir, "bed"));
  EXPECT_TRUE(std::isfinite(older.fit.a));
  EXPECT_FALSE(older.settle_capped);
  EXPECT_TRUE(std::isnan(older.settle_s));
  EXPECT_TRUE(std::isnan(older.bed_height_m));
  EXPECT_TRUE(std::isnan(older.bed_mean_abs_cos_vertical));
  fs::remove_all(dir);
}

TEST(Archive, OlderArchiveHasNoLogisticFit) {
  const fs::path dir = fresh_dir("older");
  const fs::path file = archive::write_archive(dir, curve_record("older"));
  {  // what an archive written before the summary holds: no logistic group, no t50/t90_raw
    H5::H5File h5(file.string(), H5F_ACC_RDWR);
    H5::Group fit = h5.openGroup("/job/older/fit");
    fit.unlink("logistic");
    fit.removeAttr("t50_raw");
    fit.removeAttr("t90_raw");
  }
  const archive::JobRecord read = archive::read_archive(file);
  EXPECT_TRUE(std::isfinite(read.fit.a));
  EXPECT_TRUE(std::isnan(read.fit.t50_raw_s));
  EXPECT_EQ(read.fit.logistic.model, "logistic");
  EXPECT_TRUE(std::isnan(read.fit.logistic.a));
  EXPECT_FALSE(read.fit.logistic.converged);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace winnow::server
