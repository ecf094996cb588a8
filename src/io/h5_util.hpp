#pragma once
// Private helpers over the HDF5 C API for the readers in src/io (not part of the public interface).
// Every failure becomes an esvo::IoError whose message names the file and the dataset.

#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <string>
#include <vector>

namespace esvo::io::h5 {

// Owns one HDF5 identifier (file, dataset, dataspace, property list, type) and closes it.
class Hid {
 public:
  Hid() = default;
  explicit Hid(hid_t id) noexcept : id_(id) {}
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  Hid(Hid&& o) noexcept : id_(o.id_) { o.id_ = H5I_INVALID_HID; }
  Hid& operator=(Hid&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      o.id_ = H5I_INVALID_HID;
    }
    return *this;
  }
  ~Hid() { reset(); }
  void reset() noexcept {
    if (id_ >= 0) H5Idec_ref(id_);
    id_ = H5I_INVALID_HID;
  }
  [[nodiscard]] hid_t get() const noexcept { return id_; }
  [[nodiscard]] bool valid() const noexcept { return id_ >= 0; }

 private:
  hid_t id_ = H5I_INVALID_HID;
};

// Turns off HDF5's automatic error-stack printing (we report errors ourselves). Idempotent.
void silence_errors() noexcept;

// Opens an HDF5 file read-only: IoError if it is missing, not HDF5, truncated or corrupt.
[[nodiscard]] Hid open_file(const std::filesystem::path& path);

// True if every component of `name` ("/davis/left/events") exists as a link.
[[nodiscard]] bool exists(hid_t file, const std::string& name);

// Opens a dataset: IoError "<file>: dataset <name> not found" otherwise.
[[nodiscard]] Hid open_dataset(hid_t file, const std::filesystem::path& path, const std::string& name,
                               hid_t dapl = H5P_DEFAULT);

struct DatasetShape {
  std::vector<hsize_t> dims;
  H5T_class_t type_class = H5T_NO_CLASS;
  std::size_t type_size = 0;
  bool is_signed = false;
  [[nodiscard]] std::string describe() const;  // e.g. "float64 (1000, 4)"
};
[[nodiscard]] DatasetShape shape_of(hid_t dataset);

// Fails with an IoError naming the file, the dataset and the filter (and the Debian package for Blosc)
// if a filter of the dataset's pipeline is not available.
void require_filters(hid_t dataset, const std::filesystem::path& path, const std::string& name);

// Chunk length (rows) of a 1-D or N-D chunked dataset's first dimension; 0 if contiguous.
[[nodiscard]] hsize_t chunk_rows(hid_t dataset);

// Reads a hyperslab [offset, offset + count) of a dataset into `out` (memory type `mem_type`, as many
// elements as the product of count). IoError on failure.
// (initializer lists, not vectors: no allocation per block read.)
void read_hyperslab(hid_t dataset, hid_t mem_type, std::initializer_list<hsize_t> offset,
                    std::initializer_list<hsize_t> count, void* out, const std::filesystem::path& path,
                    const std::string& name);

// Reads a whole dataset converted to double / float / int64.
[[nodiscard]] std::vector<double> read_all_f64(hid_t file, const std::filesystem::path& path, const std::string& name,
                                               DatasetShape* shape = nullptr);
[[nodiscard]] std::vector<float> read_all_f32(hid_t file, const std::filesystem::path& path, const std::string& name,
                                              DatasetShape* shape = nullptr);
[[nodiscard]] std::vector<std::int64_t> read_all_i64(hid_t file, const std::filesystem::path& path,
                                                     const std::string& name, DatasetShape* shape = nullptr);

// True if the file starts with the HDF5 signature.
[[nodiscard]] bool has_hdf5_signature(const std::filesystem::path& path);

}  // namespace esvo::io::h5
