// SPDX-License-Identifier: MIT
#include "winnow/archive/archive.hpp"

#include "archive_folder.hpp"
#include "sealed_file.hpp"
#include "xdmf.hpp"

#include <H5Cpp.h>

#include <algorithm>
#include <cerrno>
#include <initializer_list>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <type_traits>
#include <utility>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace winnow::archive {

namespace fs = std::filesystem;
using detail::io_error_note;
using detail::sync_file;
using detail::StrawPolylines;
using detail::straw_polylines;
using detail::write_xdmf;

namespace {

const H5::StrType& utf8_string_type() {
  static const H5::StrType type = [] {
    H5::StrType t(H5::PredType::C_S1, H5T_VARIABLE);
    t.setCset(H5T_CSET_UTF8);
    return t;
  }();
  return type;
}

void put(H5::H5Object& object, const char* name, const std::string& value) {
  H5::Attribute attribute = object.createAttribute(name, utf8_string_type(), H5::DataSpace(H5S_SCALAR));
  const char* data = value.c_str();
  attribute.write(utf8_string_type(), &data);
}
void put(H5::H5Object& object, const char* name, double value) {
  object.createAttribute(name, H5::PredType::NATIVE_DOUBLE, H5::DataSpace(H5S_SCALAR))
      .write(H5::PredType::NATIVE_DOUBLE, &value);
}
void put(H5::H5Object& object, const char* name, std::uint64_t value) {
  object.createAttribute(name, H5::PredType::NATIVE_UINT64, H5::DataSpace(H5S_SCALAR))
      .write(H5::PredType::NATIVE_UINT64, &value);
}

// A boolean as h5py writes and reads one (numpy.bool_): an HDF5 enum over int8 with members
// FALSE = 0 and TRUE = 1. h5py, pandas and h5dump (H5T_ENUM { FALSE 0; TRUE 1; }) show true/false;
// archives before it hold 0/1 as uint64, which get_bool reads too.
const H5::EnumType& bool_type() {
  static const H5::EnumType type = [] {
    H5::EnumType t(H5::PredType::NATIVE_INT8);
    std::int8_t no = 0, yes = 1;  // EnumType::insert takes void*
    t.insert("FALSE", &no);
    t.insert("TRUE", &yes);
    return t;
  }();
  return type;
}
void put(H5::H5Object& object, const char* name, bool value) {
  const std::int8_t stored = value ? 1 : 0;
  object.createAttribute(name, bool_type(), H5::DataSpace(H5S_SCALAR)).write(bool_type(), &stored);
}

// An attribute read into one value must hold one value of that class: HDF5 would write every
// element of an array attribute through the one pointer (past the value: a mutated or foreign
// file must never get that far).
H5::Attribute one_value(const H5::H5Object& object, const char* name, H5T_class_t expected) {
  H5::Attribute attribute = object.openAttribute(name);
  const hssize_t points = attribute.getSpace().getSimpleExtentNpoints();
  if (points != 1) {
    throw std::runtime_error("attribute " + object.getObjName() + "/" + name + ": " + std::to_string(points) +
                             " values, expected one");
  }
  const H5T_class_t found = attribute.getTypeClass();
  const bool number = expected != H5T_STRING && (found == H5T_FLOAT || found == H5T_INTEGER);
  if (found != expected && !number) {
    throw std::runtime_error("attribute " + object.getObjName() + "/" + name + ": of HDF5 type class " +
                             std::to_string(static_cast<int>(found)) + ", expected " +
                             (expected == H5T_STRING ? "a string" : expected == H5T_ENUM ? "a boolean" : "a number"));
  }
  return attribute;
}

std::string get_string(const H5::H5Object& object, const char* name) {
  if (!object.attrExists(name)) return {};
  H5::Attribute attribute = one_value(object, name, H5T_STRING);
  std::string value;
  attribute.read(attribute.getStrType(), value);
  return value;
}
double get_double(const H5::H5Object& object, const char* name) {
  if (!object.attrExists(name)) return std::nan("");
  double value = 0.0;
  one_value(object, name, H5T_FLOAT).read(H5::PredType::NATIVE_DOUBLE, &value);
  return value;
}
std::uint64_t get_u64(const H5::H5Object& object, const char* name) {
  if (!object.attrExists(name)) return 0;
  std::uint64_t value = 0;
  one_value(object, name, H5T_INTEGER).read(H5::PredType::NATIVE_UINT64, &value);
  return value;
}
// The enum of bool_type(), or a number (0 = false) from an archive written before it. An enum of
// other member names does not convert: HDF5 throws, and the reader names the archive.
bool get_bool(const H5::H5Object& object, const char* name) {
  if (!object.attrExists(name)) return false;
  H5::Attribute attribute = one_value(object, name, H5T_ENUM);
  if (attribute.getTypeClass() != H5T_ENUM) return get_u64(object, name) != 0;
  std::int8_t value = 0;
  attribute.read(bool_type(), &value);
  return value != 0;
}

// Attributes renamed to carry their unit: an archive written before has the older name.
constexpr std::pair<const char*, const char*> older_attribute_names[] = {
    {"t50_fit_s", "t50_fit"}, {"t80_fit_s", "t80_fit"}, {"t90_fit_s", "t90_fit"},
    {"t50_raw_s", "t50_raw"}, {"t80_raw_s", "t80_raw"}, {"t90_raw_s", "t90_raw"},
};
double get_seconds(const H5::H5Object& object, const char* name) {
  if (object.attrExists(name)) return get_double(object, name);
  for (const auto& [current, older] : older_attribute_names) {
    if (std::strcmp(current, name) == 0) return get_double(object, older);
  }
  return std::nan("");
}

// The job group's attributes of the settling and the bed, by name: writing and reading walk this.
constexpr std::pair<const char*, double JobRecord::*> bed_attributes[] = {
    {"settle_s", &JobRecord::settle_s},
    {"settle_kinetic_energy_per_body_j", &JobRecord::settle_kinetic_energy_per_body_j},
    {"bed_height_m", &JobRecord::bed_height_m},
    {"bed_solid_fraction", &JobRecord::bed_solid_fraction},
    {"bed_kinetic_energy_j", &JobRecord::bed_kinetic_energy_j},
    {"bed_mean_abs_cos_vertical", &JobRecord::bed_mean_abs_cos_vertical},
    {"bed_box_z_m", &JobRecord::bed_box_z_m},
};

// The attributes of one model's fit, by name: writing and reading walk this one list.
template <class Fit, class Visitor>
  requires std::is_same_v<std::remove_const_t<Fit>, ModelFitRecord>
void visit_fit(Fit& fit, Visitor&& visit) {
  visit("model", fit.model);
  visit("a", fit.a);
  visit("b", fit.b);
  visit("a_stderr", fit.a_stderr);
  visit("b_stderr", fit.b_stderr);
  visit("r2", fit.r2);
  visit("rmse", fit.rmse);
  visit("t50_fit_s", fit.t50_fit_s);
  visit("t80_fit_s", fit.t80_fit_s);
  visit("t90_fit_s", fit.t90_fit_s);
  visit("converged", fit.converged);
  visit("message", fit.message);
}

void put_fit(H5::H5Object& group, const ModelFitRecord& fit) {
  visit_fit(fit, [&](const char* name, const auto& value) { put(group, name, value); });
}

// Absent attributes read as NaN, "" and false.
ModelFitRecord get_fit(const H5::H5Object& group) {
  ModelFitRecord fit;
  visit_fit(fit, [&](const char* name, auto& value) {
    using T = std::remove_cvref_t<decltype(value)>;
    if constexpr (std::is_same_v<T, bool>) value = get_bool(group, name);
    else if constexpr (std::is_same_v<T, double>) value = get_seconds(group, name);
    else value = get_string(group, name);
  });
  return fit;
}

// A fit that an archive written before it was kept does not hold.
ModelFitRecord not_archived(std::string model) {
  ModelFitRecord fit;
  visit_fit(fit, [](const char*, auto& value) {
    if constexpr (std::is_same_v<std::remove_cvref_t<decltype(value)>, double>) value = std::nan("");
  });
  fit.model = std::move(model);
  fit.message = "not in this archive";
  return fit;
}

void put(H5::H5Object& object, const char* name, const std::vector<const char*>& values) {
  const hsize_t count = values.size();
  H5::Attribute attribute = object.createAttribute(name, utf8_string_type(), H5::DataSpace(1, &count));
  attribute.write(utf8_string_type(), values.data());
}

// The columns of the straw_passed table and their units, written as its attributes.
constexpr const char* straw_pass_columns[] = {"t", "mass", "x", "y", "z", "axis_x", "axis_y", "axis_z",
                                              "tilt", "max_bend", "end_on"};
constexpr const char* straw_pass_units[] = {"s", "kg", "m", "m", "m", "1", "1", "1", "rad", "rad", "1"};
constexpr hsize_t straw_pass_width = std::size(straw_pass_columns);
// The curve's columns, named as the CSV header of `winnow export` (t_s,S).
constexpr const char* curve_columns[] = {"t_s", "S"};
constexpr const char* curve_units[] = {"s", "1"};
static_assert(std::size(straw_pass_units) == straw_pass_width);

/// A chunked, shuffled, deflated float64 table (rows × columns) with an unlimited first dimension.
void write_table(H5::Group& group, const char* name, const double* data, std::size_t rows, hsize_t columns) {
  const hsize_t dims[2] = {rows, columns};
  const hsize_t max_dims[2] = {H5S_UNLIMITED, columns};
  const hsize_t chunk[2] = {std::max<hsize_t>(1, std::min<hsize_t>(rows, 4096)), columns};
  H5::DSetCreatPropList properties;
  properties.setChunk(2, chunk);
  properties.setShuffle();
  properties.setDeflate(4);
  H5::DataSet dataset = group.createDataSet(name, H5::PredType::NATIVE_DOUBLE,
                                            H5::DataSpace(2, dims, max_dims), properties);
  if (rows > 0) dataset.write(data, H5::PredType::NATIVE_DOUBLE);
}

void write_straw_passes(H5::Group& job, const JobRecord& record) {
  std::vector<double> rows;
  rows.reserve(straw_pass_width * record.straw_passed.size());
  for (const StrawPassRecord& p : record.straw_passed) {
    rows.insert(rows.end(), {p.t_s, p.mass_kg, p.position_m[0], p.position_m[1], p.position_m[2], p.axis[0],
                             p.axis[1], p.axis[2], p.tilt_rad, p.max_bend_rad, p.end_on ? 1.0 : 0.0});
  }
  write_table(job, "straw_passed", rows.data(), record.straw_passed.size(), straw_pass_width);
  H5::DataSet table = job.openDataSet("straw_passed");
  put(table, "columns", std::vector<const char*>(std::begin(straw_pass_columns), std::end(straw_pass_columns)));
  put(table, "units", std::vector<const char*>(std::begin(straw_pass_units), std::end(straw_pass_units)));
  put(table, "end_on_max_tilt_rad", record.straw_end_on_max_tilt_rad);
  const StrawPassCounts counts = record.straw_pass_counts();
  put(job, "straw_passed_count", counts.passed);
  put(job, "straw_passed_end_on", counts.end_on);
  put(job, "straw_passed_tilted", counts.tilted);
}

void write_pairs(H5::Group& group, const char* name, const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> rows(2 * a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    rows[2 * i] = a[i];
    rows[2 * i + 1] = b[i];
  }
  write_table(group, name, rows.data(), a.size(), 2);
}

/// The most numbers one table may hold: 2^26 float64 = 512 MiB. The largest the server writes is
/// a snapshot of max_bodies = 2e5 bodies × 3 = 6e5; a curve has duration_s / sample_interval_s
/// rows (1e3 by default). A mutated header may claim 2^64 rows: refused before allocating.
constexpr hsize_t max_table_values = hsize_t{1} << 26;

/// A (rows × columns) float64 table as write_table writes it: rank 2, `columns` one of
/// `allowed_columns`, numbers. Anything else (a dataset of rank 1 or 3, 5 columns where 2 are
/// read, a string dataset, an absurd size) throws naming the dataset, before any read.
std::vector<double> read_table(const H5::Group& group, const char* name, std::initializer_list<hsize_t> allowed_columns,
                               hsize_t& rows, hsize_t& columns) {
  H5::DataSet dataset = group.openDataSet(name);
  const std::string where = group.getObjName() + "/" + name;
  H5::DataSpace space = dataset.getSpace();
  const int rank = space.getSimpleExtentNdims();
  if (rank != 2) throw std::runtime_error("dataset " + where + ": rank " + std::to_string(rank) + ", expected 2");
  hsize_t dims[2] = {0, 0};
  space.getSimpleExtentDims(dims);
  rows = dims[0];
  columns = dims[1];
  if (std::find(allowed_columns.begin(), allowed_columns.end(), columns) == allowed_columns.end()) {
    std::string expected;
    for (hsize_t c : allowed_columns) expected += (expected.empty() ? "" : " or ") + std::to_string(c);
    throw std::runtime_error("dataset " + where + ": " + std::to_string(rows) + " × " + std::to_string(columns) +
                             ", expected " + expected + " columns");
  }
  if (rows > max_table_values / columns) {
    throw std::runtime_error("dataset " + where + ": " + std::to_string(rows) + " × " + std::to_string(columns) +
                             " values, more than the " + std::to_string(max_table_values) + " an archive may hold");
  }
  const H5T_class_t type = dataset.getTypeClass();
  if (type != H5T_FLOAT && type != H5T_INTEGER) {
    throw std::runtime_error("dataset " + where + ": of HDF5 type class " + std::to_string(static_cast<int>(type)) +
                             ", expected numbers");
  }
  std::vector<double> data(rows * columns);
  if (!data.empty()) dataset.read(data.data(), H5::PredType::NATIVE_DOUBLE);
  return data;
}

/// The snapshot's `straw_polylines` dataset (int64): (straws × nodes per straw), or the Mixed list.
void write_straw_polylines(H5::Group& group, const StrawPolylines& p) {
  const hsize_t dims[2] = {p.straws, p.nodes_per_straw};
  const hsize_t flat = p.connectivity.size();
  const H5::DataSpace space = p.nodes_per_straw > 0 ? H5::DataSpace(2, dims) : H5::DataSpace(1, &flat);
  H5::DSetCreatPropList properties;
  const hsize_t chunk[2] = {std::max<hsize_t>(1, std::min<hsize_t>(p.straws, 4096)), std::max<hsize_t>(1, p.nodes_per_straw)};
  const hsize_t flat_chunk = std::max<hsize_t>(1, std::min<hsize_t>(flat, 1 << 16));
  properties.setChunk(p.nodes_per_straw > 0 ? 2 : 1, p.nodes_per_straw > 0 ? chunk : &flat_chunk);
  properties.setShuffle();
  properties.setDeflate(4);
  group.createDataSet("straw_polylines", H5::PredType::STD_I64LE, space, properties)
      .write(p.connectivity.data(), H5::PredType::NATIVE_INT64);
}
}  // namespace

fs::path archive_path(const fs::path& dir, const std::string& job_id) { return dir / (job_id + ".h5"); }

fs::path write_archive(const fs::path& dir, const JobRecord& record, const TemporaryFolder* temporaries) {
  H5::Exception::dontPrint();
  fs::create_directories(dir);
  const fs::path final_path = archive_path(dir, record.job_id);
  if (fs::exists(final_path)) throw ArchiveExists("job " + record.job_id + " is already archived at " + final_path.string());
  std::optional<TemporaryFolder> own;
  if (temporaries == nullptr) temporaries = &own.emplace(dir, "pid " + std::to_string(::getpid()));
  const fs::path temporary = temporaries->path() / (record.job_id + ".h5.tmp");
  fs::remove(temporary);
  try {
    H5::H5File file = detail::create_sealable_file(temporary);
    H5::Group job_root = file.createGroup("job");
    H5::Group job = job_root.createGroup(record.job_id);
    put(job, "job_id", record.job_id);
    put(job, "request", record.request_json);
    put(job, "crop", record.crop_json);
    put(job, "settings", record.settings_json);
    put(job, "server_id", record.server_id);
    put(job, "versions", record.versions);
    put(job, "accepted", record.accepted_utc);
    put(job, "started", record.started_utc);
    put(job, "finished", record.finished_utc);
    put(job, "seed", record.seed);
    put(job, "wall_s", record.wall_s);
    put(job, "steps", record.steps);
    put(job, "dt_s", record.dt_s);
    put(job, "released_grain_mass_kg", record.released_grain_mass_kg);
    put(job, "straw_mass_kg", record.straw_mass_kg);
    put(job, "grain_count", record.grain_count);
    put(job, "straw_count", record.straw_count);
    put(job, "reached_stop_fraction", record.reached_stop_fraction);
    put(job, "settle_capped", record.settle_capped);
    for (const auto& [name, member] : bed_attributes) put(job, name, record.*member);
    write_pairs(job, "curve", record.t_s, record.fraction);
    H5::DataSet curve = job.openDataSet("curve");
    put(curve, "columns", std::vector<const char*>(std::begin(curve_columns), std::end(curve_columns)));
    put(curve, "units", std::vector<const char*>(std::begin(curve_units), std::end(curve_units)));
    write_straw_passes(job, record);
    H5::Group fit = job.createGroup("fit");
    put_fit(fit, record.fit);
    put(fit, "t50_raw_s", record.fit.t50_raw_s);
    put(fit, "t80_raw_s", record.fit.t80_raw_s);
    put(fit, "t90_raw_s", record.fit.t90_raw_s);
    H5::Group logistic = fit.createGroup("logistic");
    put_fit(logistic, record.fit.logistic);
    H5::Group snapshots = job.createGroup("snapshots");
    for (std::size_t k = 0; k < record.snapshots.size(); ++k) {
      const auto& s = record.snapshots[k];
      H5::Group g = snapshots.createGroup(std::to_string(k));
      put(g, "time_s", s.time_s);
      put(g, "box_z_m", s.box_z_m);
      write_table(g, "sphere_positions", s.sphere_positions_m.empty() ? nullptr : s.sphere_positions_m[0].data(),
                  s.sphere_positions_m.size(), 3);
      write_table(g, "sphere_radii", s.sphere_radii_m.data(), s.sphere_radii_m.size(), 1);
      write_table(g, "straw_nodes", s.straw_nodes_m.empty() ? nullptr : s.straw_nodes_m[0].data(),
                  s.straw_nodes_m.size(), 3);
      std::vector<double> offsets(s.straw_offsets.begin(), s.straw_offsets.end());
      write_table(g, "straw_offsets", offsets.data(), offsets.size(), 1);
      const StrawPolylines polylines = straw_polylines(s);
      if (polylines.straws > 0) write_straw_polylines(g, polylines);  // for the XDMF sidecar
    }
    file.flush(H5F_SCOPE_GLOBAL);
    file.close();
  } catch (const H5::Exception& e) {
    const std::string why = io_error_note(errno);  // before the remove can change errno
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw std::runtime_error("HDF5 error writing " + temporary.string() + ": " + e.getDetailMsg() + why);
  }
  try {
    seal_archive(temporary);
    // The bytes durable before the name appears; a failed fsync is a failed write.
    sync_file(temporary);
    if (!record.snapshots.empty()) write_xdmf(dir, record, temporaries->path());
    // link() fails with EEXIST instead of replacing: never overwrite an archived result.
    if (::link(temporary.c_str(), final_path.c_str()) != 0) {
      const int error = errno;
      if (error == EEXIST) throw ArchiveExists("job " + record.job_id + " is already archived at " + final_path.string());
      throw std::runtime_error("cannot create " + final_path.string() + ": " + std::strerror(error));
    }
    sync_folder(dir);  // the new name, durable
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw;
  }
  fs::remove(temporary);
  sync_folder(temporaries->path());
  return final_path;
}

JobRecord read_archive(const fs::path& path, bool with_snapshots) {
  H5::Exception::dontPrint();
  JobRecord record;
  try {
    detail::check_seal(path, false, "archive");  // before HDF5 parses anything
    H5::H5File file(path.string(), H5F_ACC_RDONLY);
    H5::Group root = file.openGroup("job");
    if (root.getNumObjs() != 1) throw std::runtime_error(path.string() + ": expected exactly one job in /job");
    record.job_id = root.getObjnameByIdx(0);
    H5::Group job = root.openGroup(record.job_id);
    record.request_json = get_string(job, "request");
    record.crop_json = get_string(job, "crop");
    record.settings_json = get_string(job, "settings");
    record.server_id = get_string(job, "server_id");
    record.versions = get_string(job, "versions");
    record.accepted_utc = get_string(job, "accepted");
    record.started_utc = get_string(job, "started");
    record.finished_utc = get_string(job, "finished");
    record.seed = get_u64(job, "seed");
    record.wall_s = get_double(job, "wall_s");
    record.steps = get_u64(job, "steps");
    record.dt_s = get_double(job, "dt_s");
    record.released_grain_mass_kg = get_double(job, "released_grain_mass_kg");
    record.straw_mass_kg = get_double(job, "straw_mass_kg");
    record.grain_count = get_u64(job, "grain_count");
    record.straw_count = get_u64(job, "straw_count");
    record.reached_stop_fraction = get_bool(job, "reached_stop_fraction");
    record.settle_capped = get_bool(job, "settle_capped");
    for (const auto& [name, member] : bed_attributes) record.*member = get_double(job, name);
    hsize_t rows = 0, columns = 0;
    auto curve = read_table(job, "curve", {2}, rows, columns);
    for (hsize_t i = 0; i < rows; ++i) {
      record.t_s.push_back(curve[2 * i]);
      record.fraction.push_back(curve[2 * i + 1]);
    }
    // (m × 11), or (m × 2) t, mass from an archive written before the orientation was kept.
    const auto straw = read_table(job, "straw_passed", {2, straw_pass_width}, rows, columns);
    for (hsize_t i = 0; i < rows; ++i) {
      const double* row = &straw[columns * i];
      StrawPassRecord p;
      p.t_s = row[0];
      p.mass_kg = row[1];
      if (columns >= straw_pass_width) {
        p.position_m = {row[2], row[3], row[4]};
        p.axis = {row[5], row[6], row[7]};
        p.tilt_rad = row[8];
        p.max_bend_rad = row[9];
        p.end_on = row[10] == 1.0;
      }
      record.straw_passed.push_back(p);
    }
    record.straw_end_on_max_tilt_rad = get_double(job.openDataSet("straw_passed"), "end_on_max_tilt_rad");
    H5::Group fit = job.openGroup("fit");
    static_cast<ModelFitRecord&>(record.fit) = get_fit(fit);
    record.fit.t50_raw_s = get_seconds(fit, "t50_raw_s");
    record.fit.t80_raw_s = get_seconds(fit, "t80_raw_s");
    record.fit.t90_raw_s = get_seconds(fit, "t90_raw_s");
    record.fit.logistic = fit.nameExists("logistic") ? get_fit(fit.openGroup("logistic")) : not_archived("logistic");
    if (with_snapshots && job.nameExists("snapshots")) {
      H5::Group snapshots = job.openGroup("snapshots");
      for (hsize_t k = 0; k < snapshots.getNumObjs(); ++k) {
        H5::Group g = snapshots.openGroup(std::to_string(k));
        SnapshotRecord s;
        s.time_s = get_double(g, "time_s");
        s.box_z_m = get_double(g, "box_z_m");
        auto positions = read_table(g, "sphere_positions", {3}, rows, columns);
        for (hsize_t i = 0; i < rows; ++i) s.sphere_positions_m.push_back({positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]});
        s.sphere_radii_m = read_table(g, "sphere_radii", {1}, rows, columns);
        auto nodes = read_table(g, "straw_nodes", {3}, rows, columns);
        for (hsize_t i = 0; i < rows; ++i) s.straw_nodes_m.push_back({nodes[3 * i], nodes[3 * i + 1], nodes[3 * i + 2]});
        // Offsets index straw_nodes: whole numbers, rising, within it (a cast of NaN or 1e300 is
        // undefined behaviour, an offset past the nodes a read out of bounds for the reader).
        for (double o : read_table(g, "straw_offsets", {1}, rows, columns)) {
          const double last = s.straw_offsets.empty() ? 0.0 : static_cast<double>(s.straw_offsets.back());
          const bool first = s.straw_offsets.empty();
          if (!(o >= last && o <= static_cast<double>(s.straw_nodes_m.size()) && o == std::floor(o)) ||
              (first && o != 0.0)) {
            char shown_value[32];
            std::snprintf(shown_value, sizeof shown_value, "%.6g", o);
            throw std::runtime_error("dataset " + g.getObjName() + "/straw_offsets: value " + shown_value +
                                     ", expected whole numbers rising from 0 to " +
                                     std::to_string(s.straw_nodes_m.size()) + " (the straw nodes)");
          }
          s.straw_offsets.push_back(static_cast<std::uint64_t>(o));
        }
        record.snapshots.push_back(std::move(s));
      }
    }
  } catch (const H5::Exception& e) {
    throw std::runtime_error("cannot read archive " + path.string() + ": " + e.getDetailMsg());
  } catch (const std::length_error& e) {
    throw std::runtime_error("cannot read archive " + path.string() + ": " + e.what());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("cannot read archive " + path.string() + ": " + e.what());
  }
  return record;
}

std::optional<std::string> finished_archive_problem(const fs::path& file, const std::string& job_id) {
  std::error_code error;
  if (!fs::is_regular_file(file, error)) return file.string() + ": not a file";
  try {
    const JobRecord record = read_archive(file);
    if (record.job_id != job_id) return file.string() + ": holds job '" + record.job_id + "', not '" + job_id + "'";
    if (record.fit.model.empty()) return file.string() + ": holds no fit";
    return std::nullopt;
  } catch (const std::exception& e) {
    return e.what();
  }
}

StrawPassCounts JobRecord::straw_pass_counts() const {
  StrawPassCounts counts;
  counts.passed = straw_passed.size();
  for (const StrawPassRecord& p : straw_passed) {
    if (std::isnan(p.tilt_rad)) continue;  // not classified (an older archive)
    (p.end_on ? counts.end_on : counts.tilted) += 1;
  }
  return counts;
}

}  // namespace winnow::archive

namespace winnow::archive {
std::string hdf5_version() {
  return "HDF5 " + std::to_string(H5_VERS_MAJOR) + "." + std::to_string(H5_VERS_MINOR) + "." +
         std::to_string(H5_VERS_RELEASE);
}
}  // namespace winnow::archive
