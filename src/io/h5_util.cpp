#include "h5_util.hpp"

#include <H5PLpublic.h>
#include <fmt/format.h>

#include <fstream>
#include <numeric>

#include "esvo/common/error.hpp"

namespace esvo::io::h5 {
namespace fs = std::filesystem;

void silence_errors() noexcept { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

bool has_hdf5_signature(const fs::path& path) {
  static constexpr char kSignature[8] = {'\x89', 'H', 'D', 'F', '\r', '\n', '\x1a', '\n'};
  std::ifstream in(path, std::ios::binary);
  char buf[8] = {};
  if (!in.read(buf, 8)) return false;
  return std::equal(buf, buf + 8, kSignature);
}

Hid open_file(const fs::path& path) {
  silence_errors();
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(fmt::format("{}: file not found", path.string()));
  if (!fs::is_regular_file(path, ec)) throw IoError(fmt::format("{}: not a regular file", path.string()));
  if (!has_hdf5_signature(path)) {
    throw IoError(fmt::format("{}: not an HDF5 file (no HDF5 signature; corrupt or wrong file?)", path.string()));
  }
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) {
    throw IoError(fmt::format("{}: cannot open the HDF5 file (truncated or corrupt)", path.string()));
  }
  return Hid(f);
}

bool exists(hid_t file, const std::string& name) {
  // Check each prefix: H5Lexists fails (rather than returning false) when an intermediate group is missing.
  std::size_t pos = 0;
  while (pos != std::string::npos) {
    pos = name.find('/', pos + 1);
    const std::string prefix = name.substr(0, pos);
    if (prefix.empty() || prefix == "/") continue;
    if (H5Lexists(file, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
  }
  return true;
}

Hid open_dataset(hid_t file, const fs::path& path, const std::string& name, hid_t dapl) {
  if (!exists(file, name)) throw IoError(fmt::format("{}: dataset {} not found", path.string(), name));
  const hid_t d = H5Dopen2(file, name.c_str(), dapl);
  if (d < 0) throw IoError(fmt::format("{}: {} cannot be opened as a dataset", path.string(), name));
  return Hid(d);
}

std::string DatasetShape::describe() const {
  std::string t;
  switch (type_class) {
    case H5T_FLOAT:
      t = fmt::format("float{}", 8 * type_size);
      break;
    case H5T_INTEGER:
      t = fmt::format("{}int{}", is_signed ? "" : "u", 8 * type_size);
      break;
    case H5T_STRING:
      t = "string";
      break;
    case H5T_COMPOUND:
      t = "compound";
      break;
    default:
      t = "non-numeric";
      break;
  }
  std::string d = "(";
  for (std::size_t i = 0; i < dims.size(); ++i) d += (i ? ", " : "") + std::to_string(dims[i]);
  if (dims.size() == 1) d += ",";
  return t + " " + d + ")";
}

DatasetShape shape_of(hid_t dataset) {
  DatasetShape s;
  Hid space(H5Dget_space(dataset));
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank > 0) {
    s.dims.resize(static_cast<std::size_t>(rank));
    H5Sget_simple_extent_dims(space.get(), s.dims.data(), nullptr);
  }
  Hid type(H5Dget_type(dataset));
  s.type_class = H5Tget_class(type.get());
  s.type_size = H5Tget_size(type.get());
  if (s.type_class == H5T_INTEGER) s.is_signed = H5Tget_sign(type.get()) == H5T_SGN_2;
  return s;
}

void require_filters(hid_t dataset, const fs::path& path, const std::string& name) {
  Hid dcpl(H5Dget_create_plist(dataset));
  const int n = H5Pget_nfilters(dcpl.get());
  for (int i = 0; i < n; ++i) {
    unsigned flags = 0;
    std::size_t n_cd = 0;
    char filter_name[128] = {};
    unsigned config = 0;
    const H5Z_filter_t id = H5Pget_filter2(dcpl.get(), static_cast<unsigned>(i), &flags, &n_cd, nullptr,
                                           sizeof filter_name, filter_name, &config);
    if (id < 0) continue;
    if (H5Zfilter_avail(id) > 0) continue;
    if (id == 32001) {
      throw IoError(fmt::format(
          "{}: dataset {} is Blosc-compressed (HDF5 filter 32001) but the Blosc filter plugin is not available; "
          "install the Debian package hdf5-filter-plugin-blosc-serial (or point HDF5_PLUGIN_PATH to a directory "
          "with libH5Zblosc.so)",
          path.string(), name));
    }
    throw IoError(
        fmt::format("{}: dataset {} needs HDF5 filter {} ({}), which is not available (missing plugin; "
                    "check HDF5_PLUGIN_PATH)",
                    path.string(), name, static_cast<int>(id), filter_name[0] ? filter_name : "unknown"));
  }
}

hsize_t chunk_rows(hid_t dataset) {
  Hid dcpl(H5Dget_create_plist(dataset));
  if (H5Pget_layout(dcpl.get()) != H5D_CHUNKED) return 0;
  hsize_t dims[8] = {};
  const int rank = H5Pget_chunk(dcpl.get(), 8, dims);
  return rank > 0 ? dims[0] : 0;
}

void read_hyperslab(hid_t dataset, hid_t mem_type, std::initializer_list<hsize_t> offset,
                    std::initializer_list<hsize_t> count, void* out, const fs::path& path, const std::string& name) {
  Hid fspace(H5Dget_space(dataset));
  Hid mspace(H5Screate_simple(static_cast<int>(count.size()), count.begin(), nullptr));
  if (H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, offset.begin(), nullptr, count.begin(), nullptr) < 0 ||
      H5Dread(dataset, mem_type, mspace.get(), fspace.get(), H5P_DEFAULT, out) < 0) {
    throw IoError(
        fmt::format("{}: reading dataset {} at row {} failed (truncated or corrupt file, or a missing "
                    "filter plugin)",
                    path.string(), name, offset.size() == 0 ? 0 : *offset.begin()));
  }
}

namespace {

template <class T>
std::vector<T> read_all(hid_t file, const fs::path& path, const std::string& name, hid_t mem_type,
                        DatasetShape* shape_out) {
  Hid d = open_dataset(file, path, name);
  require_filters(d.get(), path, name);
  const DatasetShape s = shape_of(d.get());
  if (s.type_class != H5T_FLOAT && s.type_class != H5T_INTEGER) {
    throw IoError(
        fmt::format("{}: dataset {} has type {}, expected a numeric type", path.string(), name, s.describe()));
  }
  const hsize_t n = std::accumulate(s.dims.begin(), s.dims.end(), hsize_t{1}, std::multiplies<>());
  std::vector<T> out(static_cast<std::size_t>(n));
  if (n > 0 && H5Dread(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0) {
    throw IoError(fmt::format("{}: reading dataset {} failed (truncated or corrupt file?)", path.string(), name));
  }
  if (shape_out) *shape_out = s;
  return out;
}

}  // namespace

std::vector<double> read_all_f64(hid_t file, const fs::path& path, const std::string& name, DatasetShape* shape) {
  return read_all<double>(file, path, name, H5T_NATIVE_DOUBLE, shape);
}
std::vector<float> read_all_f32(hid_t file, const fs::path& path, const std::string& name, DatasetShape* shape) {
  return read_all<float>(file, path, name, H5T_NATIVE_FLOAT, shape);
}
std::vector<std::int64_t> read_all_i64(hid_t file, const fs::path& path, const std::string& name, DatasetShape* shape) {
  return read_all<std::int64_t>(file, path, name, H5T_NATIVE_INT64, shape);
}

}  // namespace esvo::io::h5
