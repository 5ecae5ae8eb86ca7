// SPDX-License-Identifier: MIT
#include "winnow/archive/checkpoint.hpp"

#include "archive_folder.hpp"
#include "sealed_file.hpp"
#include "winnow/archive/archive.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace winnow::archive {

namespace fs = std::filesystem;

namespace {

constexpr const char* format_name = "winnow-checkpoint";
constexpr std::uint64_t file_version = 1;

template <class T>
const H5::PredType& native_type() {
  if constexpr (std::is_same_v<T, double>) return H5::PredType::NATIVE_DOUBLE;
  if constexpr (std::is_same_v<T, std::uint64_t>) return H5::PredType::NATIVE_UINT64;
  if constexpr (std::is_same_v<T, std::uint32_t>) return H5::PredType::NATIVE_UINT32;
  if constexpr (std::is_same_v<T, std::uint8_t>) return H5::PredType::NATIVE_UINT8;
}

void write_field(H5::Group& group, const engine::StateField& field) {
  std::visit(
      [&](const auto& values) {
        using T = typename std::decay_t<decltype(values)>::value_type;
        const hsize_t dims[2] = {field.rows(), field.columns};
        H5::DataSet set = group.createDataSet(field.name, native_type<T>(), H5::DataSpace(2, dims));
        if (!values.empty()) set.write(values.data(), native_type<T>());
      },
      field.values);
}

template <class T>
engine::StateField read_values(const H5::DataSet& set, const std::string& name, hsize_t rows, hsize_t columns) {
  std::vector<T> values(rows * columns);
  if (!values.empty()) set.read(values.data(), native_type<T>());
  return {name, static_cast<std::size_t>(columns), engine::StateField::Values(std::move(values))};
}

// A dataset of the checkpoint: rank 2, an unsigned integer of 1, 4 or 8 bytes or a float64, whose
// storage is the rows × columns it claims (contiguous, uncompressed as written: a size out of
// line with the file is refused before anything is allocated).
engine::StateField read_field(const H5::Group& group, const std::string& name) {
  H5::DataSet set = group.openDataSet(name);
  H5::DataSpace space = set.getSpace();
  const int rank = space.getSimpleExtentNdims();
  if (rank != 2) throw std::runtime_error("dataset " + name + ": rank " + std::to_string(rank) + ", expected 2");
  hsize_t dims[2] = {0, 0};
  space.getSimpleExtentDims(dims);
  const H5T_class_t type_class = set.getTypeClass();
  H5::DataType type = set.getDataType();
  const std::size_t size = type.getSize();
  const bool is_float = type_class == H5T_FLOAT && size == 8;
  const bool is_unsigned = type_class == H5T_INTEGER && set.getIntType().getSign() == H5T_SGN_NONE &&
                           (size == 1 || size == 4 || size == 8);
  if (!is_float && !is_unsigned) {
    throw std::runtime_error("dataset " + name + ": of HDF5 type class " + std::to_string(static_cast<int>(type_class)) +
                             ", " + std::to_string(size) + " bytes, expected float64 or uint8/32/64");
  }
  if (dims[1] == 0 || (dims[0] > 0 && dims[1] > set.getStorageSize() / size / dims[0]) ||
      dims[0] * dims[1] * size != set.getStorageSize()) {
    throw std::runtime_error("dataset " + name + ": " + std::to_string(dims[0]) + " × " + std::to_string(dims[1]) +
                             " values in " + std::to_string(set.getStorageSize()) + " bytes of storage, expected " +
                             std::to_string(size) + " bytes a value");
  }
  if (is_float) return read_values<double>(set, name, dims[0], dims[1]);
  if (size == 8) return read_values<std::uint64_t>(set, name, dims[0], dims[1]);
  if (size == 4) return read_values<std::uint32_t>(set, name, dims[0], dims[1]);
  return read_values<std::uint8_t>(set, name, dims[0], dims[1]);
}

}  // namespace

std::uintmax_t write_checkpoint(const fs::path& file, const engine::StateRecord& record, const fs::path& temporaries) {
  H5::Exception::dontPrint();
  // In a writer's own folder the file's own name is unique enough, and no longer than it (a job id
  // of the longest length, archive.hpp file_name_overhead_bytes, still fits).
  const fs::path temporary = temporaries.empty() ? fs::path(file.string() + ".tmp") : temporaries / file.filename();
  std::error_code ignored;
  fs::remove(temporary, ignored);
  try {
    H5::H5File h5 = detail::create_sealable_file(temporary);
    H5::Group group = h5.createGroup("checkpoint");
    const H5::StrType text(H5::PredType::C_S1, std::strlen(format_name));
    group.createAttribute("format", text, H5::DataSpace(H5S_SCALAR)).write(text, format_name);
    group.createAttribute("file_version", H5::PredType::NATIVE_UINT64, H5::DataSpace(H5S_SCALAR))
        .write(H5::PredType::NATIVE_UINT64, &file_version);
    for (const engine::StateField& field : record.fields) write_field(group, field);
    h5.flush(H5F_SCOPE_GLOBAL);
    h5.close();
  } catch (const H5::Exception& e) {
    const std::string why = detail::io_error_note(errno);
    fs::remove(temporary, ignored);
    throw std::runtime_error("HDF5 error writing " + temporary.string() + ": " + e.getDetailMsg() + why);
  }
  try {
    seal_archive(temporary);
    detail::sync_file(temporary);
    fs::rename(temporary, file);
    sync_folder(file.has_parent_path() ? file.parent_path() : fs::path("."));
    if (!temporaries.empty()) sync_folder(temporaries);
  } catch (const fs::filesystem_error& e) {
    fs::remove(temporary, ignored);
    throw std::runtime_error("cannot write checkpoint " + file.string() + ": " + e.what());
  } catch (...) {
    fs::remove(temporary, ignored);
    throw;
  }
  return fs::file_size(file);
}

engine::StateRecord read_checkpoint(const fs::path& file) {
  H5::Exception::dontPrint();
  try {
    detail::check_seal(file, true, "checkpoint");  // before HDF5 parses anything
    H5::H5File h5(file.string(), H5F_ACC_RDONLY);
    if (!h5.nameExists("checkpoint")) throw std::runtime_error("no /checkpoint group: not a checkpoint");
    H5::Group group = h5.openGroup("checkpoint");
    std::string format;
    if (group.attrExists("format")) {
      H5::Attribute a = group.openAttribute("format");
      if (a.getTypeClass() == H5T_STRING && a.getSpace().getSimpleExtentNpoints() == 1) a.read(a.getStrType(), format);
    }
    if (format != format_name) throw std::runtime_error("/checkpoint is not a \"" + std::string(format_name) + "\"");
    std::uint64_t version = 0;
    if (group.attrExists("file_version")) {
      H5::Attribute a = group.openAttribute("file_version");
      if (a.getTypeClass() == H5T_INTEGER && a.getSpace().getSimpleExtentNpoints() == 1) {
        a.read(H5::PredType::NATIVE_UINT64, &version);
      }
    }
    if (version != file_version) {
      throw std::runtime_error("file_version " + std::to_string(version) + ", this build reads " + std::to_string(file_version));
    }
    engine::StateRecord record;
    const hsize_t count = group.getNumObjs();
    for (hsize_t i = 0; i < count; ++i) record.fields.push_back(read_field(group, group.getObjnameByIdx(i)));
    return record;
  } catch (const H5::Exception& e) {
    throw std::runtime_error("checkpoint " + file.string() + " does not read: " + e.getDetailMsg());
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    if (what.find(file.string()) != std::string::npos) throw;
    throw std::runtime_error("checkpoint " + file.string() + ": " + what);
  }
}

}  // namespace winnow::archive
