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
