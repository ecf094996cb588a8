#pragma once
// Small RAII layer over the HDF5 C API for the simulator's writers (private to src/sim).

#include <fmt/format.h>
#include <hdf5.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "esvo/common/error.hpp"

namespace esvo::sim::h5 {

class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      close_ = o.close_;
      o.id_ = -1;
    }
    return *this;
  }
  ~Handle() { reset(); }
  void reset() {
    if (id_ >= 0 && close_ != nullptr) close_(id_);
    id_ = -1;
  }
  [[nodiscard]] hid_t get() const noexcept { return id_; }
  [[nodiscard]] bool valid() const noexcept { return id_ >= 0; }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

inline Handle check(hid_t id, herr_t (*close)(hid_t), const std::string& what) {
  if (id < 0) throw IoError(what);
  return Handle(id, close);
}
inline void check(herr_t rc, const std::string& what) {
  if (rc < 0) throw IoError(what);
}

// Temporary sibling of `target` (same directory, so that rename is atomic).
inline std::filesystem::path temp_path(const std::filesystem::path& target) {
  return target.parent_path() / fmt::format(".{}.tmp.{}", target.filename().string(), static_cast<long>(::getpid()));
}

inline void commit(const std::filesystem::path& temp, const std::filesystem::path& target) {
  std::error_code ec;
  std::filesystem::rename(temp, target, ec);
  if (ec)
    throw IoError(fmt::format("{}: cannot rename the temporary file into place ({})", target.string(), ec.message()));
}

inline Handle create_file(const std::filesystem::path& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  return check(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose,
               fmt::format("{}: cannot create HDF5 file", path.string()));
}

inline Handle create_group(hid_t parent, const char* name, const std::string& file) {
  Handle gcpl = check(H5Pcreate(H5P_GROUP_CREATE), H5Pclose, "H5Pcreate");
  check(H5Pset_obj_track_times(gcpl.get(), 0), "H5Pset_obj_track_times");
  return check(H5Gcreate2(parent, name, H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), H5Gclose,
               fmt::format("{}: cannot create group {}", file, name));
}

inline Handle dataset_plist() {
  Handle dcpl = check(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "H5Pcreate");
  check(H5Pset_obj_track_times(dcpl.get(), 0), "H5Pset_obj_track_times");
  return dcpl;
}

// Contiguous dataset written in one go.
inline void write_dataset(hid_t parent, const char* name, hid_t file_type, hid_t mem_type,
                          const std::vector<hsize_t>& dims, const void* data, const std::string& file) {
  Handle space = check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose, "H5Screate");
  Handle dcpl = dataset_plist();
  Handle ds = check(H5Dcreate2(parent, name, file_type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT), H5Dclose,
                    fmt::format("{}: cannot create dataset {}", file, name));
  hsize_t total = 1;
  for (hsize_t d : dims) total *= d;
  if (total > 0) {
    check(H5Dwrite(ds.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
          fmt::format("{}: cannot write {}", file, name));
  }
}

}  // namespace esvo::sim::h5
