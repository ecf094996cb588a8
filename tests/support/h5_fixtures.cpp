#include "support/h5_fixtures.hpp"

#include <cmath>
#include <fstream>
#include <stdexcept>

namespace esvo::test::h5 {
namespace fs = std::filesystem;

namespace {
void check(herr_t rc, const std::string& what) {
  if (rc < 0) throw std::runtime_error("h5_fixtures: " + what + " failed");
}
}  // namespace

Writer::Writer(const fs::path& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  file_ = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file_ < 0) throw std::runtime_error("h5_fixtures: cannot create " + path.string());
}

Writer::~Writer() {
  if (file_ >= 0) H5Fclose(file_);
}

void Writer::write(const std::string& name, hid_t file_type, hid_t mem_type, const std::vector<hsize_t>& dims,
                   const void* data, Layout layout) {
  const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(lcpl, 1);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  if (layout.chunk_rows > 0 && !dims.empty() && dims[0] > 0) {
    std::vector<hsize_t> chunk = dims;
    chunk[0] = std::min(layout.chunk_rows, dims[0]);
    check(H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data()), "H5Pset_chunk");
    if (layout.blosc) {
      const unsigned cd[7] = {0, 0, 0, 0, 5 /*clevel*/, 1 /*shuffle*/, 5 /*zstd*/};
      check(H5Pset_filter(dcpl, 32001, H5Z_FLAG_MANDATORY, 7, cd), "H5Pset_filter(blosc)");
    }
  }
  const hid_t d = H5Dcreate2(file_, name.c_str(), file_type, space, lcpl, dcpl, H5P_DEFAULT);
  if (d < 0) throw std::runtime_error("h5_fixtures: cannot create dataset " + name);
  bool empty = false;
  for (hsize_t n : dims) empty = empty || n == 0;
  if (!empty) check(H5Dwrite(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "H5Dwrite " + name);
  H5Dclose(d);
  H5Pclose(dcpl);
  H5Pclose(lcpl);
  H5Sclose(space);
}

void Writer::write_scalar(const std::string& name, hid_t file_type, hid_t mem_type, const void* value) {
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(lcpl, 1);
  const hid_t d = H5Dcreate2(file_, name.c_str(), file_type, space, lcpl, H5P_DEFAULT, H5P_DEFAULT);
  if (d < 0) throw std::runtime_error("h5_fixtures: cannot create scalar " + name);
  check(H5Dwrite(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, value), "H5Dwrite " + name);
  H5Dclose(d);
  H5Pclose(lcpl);
  H5Sclose(space);
}

bool blosc_available() {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  return H5Zfilter_avail(32001) > 0;
}

void truncate_file(const fs::path& path, std::uintmax_t size) { fs::resize_file(path, size); }

void overwrite_bytes(const fs::path& path, std::uintmax_t offset, std::size_t count, char value) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(static_cast<std::streamoff>(offset));
  const std::string bytes(count, value);
  f.write(bytes.data(), static_cast<std::streamsize>(count));
}

std::vector<MvsecRow> mvsec_rows(const EventChunk& e) {
  std::vector<MvsecRow> rows(e.size());
  for (std::size_t i = 0; i < e.size(); ++i) {
    rows[i] = {static_cast<double>(e.x[i]), static_cast<double>(e.y[i]), static_cast<double>(e.t_us[i]) / 1e6,
               e.polarity[i] > 0 ? 1.0 : -1.0};
  }
  return rows;
}

void write_mvsec_data(const fs::path& path, const std::vector<MvsecRow>& left, const std::vector<MvsecRow>& right) {
  Writer w(path);
  w.write("/davis/left/events", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {left.size(), 4}, left.data());
  w.write("/davis/right/events", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {right.size(), 4}, right.data());
}

void write_mvsec_gt(const fs::path& path, const std::vector<double>& t_s, const std::vector<Mat4>& poses) {
  Writer w(path);
  std::vector<double> flat;
  flat.reserve(poses.size() * 16);
  for (const Mat4& T : poses) {
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) flat.push_back(T(r, c));
    }
  }
  w.write("/davis/left/pose", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {poses.size(), 4, 4}, flat.data());
  w.write("/davis/left/pose_ts", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {t_s.size()}, t_s.data());
}

void write_dsec_events(const fs::path& path, const EventChunk& e, const DsecLayout& layout) {
  Writer w(path);
  const std::size_t n = e.size();
  std::vector<std::uint32_t> t(n);
  std::vector<std::uint8_t> p(n);
  for (std::size_t i = 0; i < n; ++i) {
    t[i] = static_cast<std::uint32_t>(e.t_us[i] - layout.t_offset_us);
    p[i] = e.polarity[i] > 0 ? 1 : 0;
  }
  const Layout l{layout.chunk_rows, layout.blosc && blosc_available()};
  w.write("/events/x", H5T_STD_U16LE, H5T_NATIVE_UINT16, {n}, e.x.data(), l);
  w.write("/events/y", H5T_STD_U16LE, H5T_NATIVE_UINT16, {n}, e.y.data(), l);
  w.write("/events/t", H5T_STD_U32LE, H5T_NATIVE_UINT32, {n}, t.data(), l);
  w.write("/events/p", H5T_STD_U8LE, H5T_NATIVE_UINT8, {n}, p.data(), l);
  if (layout.write_t_offset) w.write_scalar("/t_offset", H5T_STD_I64LE, H5T_NATIVE_INT64, &layout.t_offset_us);
  if (layout.write_ms_to_idx) {
    // ms_to_idx[ms] = first index with t >= ms * 1000 (t relative), for ms = 0 .. last_ms + 1.
    const std::int64_t last_ms = n > 0 ? static_cast<std::int64_t>(t.back()) / 1000 : 0;
    std::vector<std::uint64_t> idx(static_cast<std::size_t>(last_ms + 2));
    std::size_t k = 0;
    for (std::size_t ms = 0; ms < idx.size(); ++ms) {
      while (k < n && static_cast<std::int64_t>(t[k]) < static_cast<std::int64_t>(ms) * 1000) ++k;
      idx[ms] = k;
    }
    w.write("/ms_to_idx", H5T_STD_U64LE, H5T_NATIVE_UINT64, {idx.size()}, idx.data());
  }
}

void write_dsec_rectify_map(const fs::path& path, SensorSize size, const std::vector<float>& map_x,
                            const std::vector<float>& map_y) {
  Writer w(path);
  std::vector<float> flat(map_x.size() * 2);
  for (std::size_t i = 0; i < map_x.size(); ++i) {
    flat[2 * i] = map_x[i];
    flat[2 * i + 1] = map_y[i];
  }
  w.write("/rectify_map", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT,
          {static_cast<hsize_t>(size.height_px), static_cast<hsize_t>(size.width_px), 2}, flat.data());
}

}  // namespace esvo::test::h5
