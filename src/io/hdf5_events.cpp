#include "esvo/io/hdf5_events.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "esvo/common/check.hpp"
#include "esvo/common/error.hpp"
#include "esvo/io/mvsec_convert.hpp"
#include "h5_util.hpp"

namespace esvo::io {
namespace {
namespace fs = std::filesystem;

// One block of converted rows, structure-of-arrays; the arrays are sized once (capacity = block rows).
struct Block {
  std::vector<std::int64_t> t;
  std::vector<std::uint16_t> x, y;
  std::vector<std::int8_t> p;
  std::size_t size = 0;
  void allocate(std::size_t n) {
    t.resize(n);
    x.resize(n);
    y.resize(n);
    p.resize(n);
  }
};

// One camera's events in one file: random access to timestamps (for seeking) and block loads.
class CameraFile {
 public:
  virtual ~CameraFile() = default;
  [[nodiscard]] virtual std::uint64_t rows() const noexcept = 0;
  [[nodiscard]] virtual std::size_t block_rows() const noexcept = 0;
  // Converted timestamp of one row.
  [[nodiscard]] virtual std::int64_t time_at(std::uint64_t row) = 0;
  // First row whose t >= t_us, for a time-sorted file.
  [[nodiscard]] virtual std::uint64_t lower_bound(std::int64_t t_us) = 0;
  // Loads rows [row0, row0 + n) (n <= block_rows) into `out`, converted; values are checked, order is not.
  virtual void load(std::uint64_t row0, std::size_t n, Block* out) = 0;
  [[nodiscard]] const std::string& where() const noexcept { return where_; }

 protected:
  std::string where_;  // "<file>: dataset <name>"
};

std::uint64_t binary_search_rows(CameraFile& f, std::uint64_t lo, std::uint64_t hi, std::int64_t t_us) {
  while (lo < hi) {
    const std::uint64_t mid = lo + (hi - lo) / 2;
    if (f.time_at(mid) < t_us) {
      lo = mid + 1;
    } else {
      hi = mid;
    }
  }
  return lo;
}

// Sequential reader of one camera: seeks once, then delivers the time-ordered stream window by window.
class CameraStream {
 public:
  CameraStream(std::unique_ptr<CameraFile> file, UnsortedPolicy policy) : file_(std::move(file)), policy_(policy) {
    block_.allocate(file_->block_rows());
  }

  CameraFile& file() noexcept { return *file_; }
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_; }

  void start(std::int64_t begin_us) {
    next_row_ = file_->rows() == 0 ? 0 : file_->lower_bound(begin_us);
    block_.size = 0;
    pos_ = 0;
  }

  // Appends the kept events with t in [w.begin_us, w.end_us); stops at the first kept event >= end.
  void read(const TimeWindow& w, EventChunk* out) {
    for (;;) {
      if (pos_ >= block_.size) {
        if (!load_next()) return;
        continue;
      }
      const std::int64_t* t = block_.t.data();
      const auto i = static_cast<std::size_t>(std::lower_bound(t + pos_, t + block_.size, w.begin_us) - t);
      const auto j = static_cast<std::size_t>(std::lower_bound(t + i, t + block_.size, w.end_us) - t);
      if (j > i) {
        const auto b = static_cast<std::ptrdiff_t>(i);
        const auto e = static_cast<std::ptrdiff_t>(j);
        out->t_us.insert(out->t_us.end(), block_.t.begin() + b, block_.t.begin() + e);
        out->x.insert(out->x.end(), block_.x.begin() + b, block_.x.begin() + e);
        out->y.insert(out->y.end(), block_.y.begin() + b, block_.y.begin() + e);
        out->polarity.insert(out->polarity.end(), block_.p.begin() + b, block_.p.begin() + e);
      }
      pos_ = j;
      if (j < block_.size) return;
    }
  }

 private:
  bool load_next() {
    const std::uint64_t n_rows = file_->rows();
    if (next_row_ >= n_rows) return false;
    const std::uint64_t b = file_->block_rows();
    const std::uint64_t end = std::min(n_rows, (next_row_ / b + 1) * b);  // blocks aligned to multiples of b
    const std::uint64_t row0 = next_row_;
    file_->load(row0, static_cast<std::size_t>(end - row0), &block_);
    next_row_ = end;
    // Order: keep an event iff t >= the last kept t (policy drop), or fail on the first decrease.
    std::size_t k = 0;
    std::int64_t last = last_t_;
    for (std::size_t i = 0; i < block_.size; ++i) {
      const std::int64_t t = block_.t[i];
      if (t < last) [[unlikely]] {
        if (policy_ == UnsortedPolicy::Error) {
          throw DataError(
              fmt::format("{} row {}: t = {} µs is before the previous event's {} µs (timestamps "
                          "decrease; input.unsorted_policy = drop drops and counts such events)",
                          file_->where(), row0 + i, t, last));
        }
        ++dropped_;
        continue;
      }
      last = t;
      if (k != i) {
        block_.t[k] = t;
        block_.x[k] = block_.x[i];
        block_.y[k] = block_.y[i];
        block_.p[k] = block_.p[i];
      }
      ++k;
    }
    block_.size = k;
    last_t_ = last;
    pos_ = 0;
    return true;
  }

  std::unique_ptr<CameraFile> file_;
  UnsortedPolicy policy_;
  Block block_;
  std::size_t pos_ = 0;
  std::uint64_t next_row_ = 0;
  std::int64_t last_t_ = std::numeric_limits<std::int64_t>::min();
  std::uint64_t dropped_ = 0;
};

// ---------------------------------------------------------------------------------------------------
// MVSEC: N x 4 float [x, y, t_s, p].

constexpr double kMaxAbsSeconds = kMvsecMaxAbsSeconds;

class MvsecCameraFile final : public CameraFile {
 public:
  MvsecCameraFile(std::shared_ptr<h5::Hid> file, fs::path path, std::string name, SensorSize sensor,
                  std::size_t block_rows)
      : file_(std::move(file)),
        path_(std::move(path)),
        name_(std::move(name)),
        sensor_(sensor),
        block_rows_(std::max<std::size_t>(1, block_rows)) {
    where_ = fmt::format("{}: dataset {}", path_.string(), name_);
    dset_ = h5::open_dataset(file_->get(), path_, name_);
    const h5::DatasetShape s = h5::shape_of(dset_.get());
    if (s.type_class != H5T_FLOAT || s.dims.size() != 2 || s.dims[1] != 4) {
      throw IoError(fmt::format("{} is {}, expected float64 (N, 4) with columns [x, y, t, p]", where_, s.describe()));
    }
    h5::require_filters(dset_.get(), path_, name_);
    rows_ = s.dims[0];
    raw_.resize(block_rows_ * 4);
  }

  std::uint64_t rows() const noexcept override { return rows_; }
  std::size_t block_rows() const noexcept override { return block_rows_; }

  std::int64_t time_at(std::uint64_t row) override {
    double t = 0.0;
    h5::read_hyperslab(dset_.get(), H5T_NATIVE_DOUBLE, {row, 2}, {1, 1}, &t, path_, name_);
    if (!(std::abs(t) < kMaxAbsSeconds)) {
      throw DataError(fmt::format("{} row {}: t = {} s is not a finite time", where_, row, t));
    }
    return std::llround(t * 1e6);
  }

  std::uint64_t lower_bound(std::int64_t t_us) override { return binary_search_rows(*this, 0, rows_, t_us); }

  void load(std::uint64_t row0, std::size_t n, Block* out) override {
    h5::read_hyperslab(dset_.get(), H5T_NATIVE_DOUBLE, {row0, 0}, {n, 4}, raw_.data(), path_, name_);
    const std::size_t bad =
        detail::convert_mvsec_rows(raw_.data(), n, sensor_, out->t.data(), out->x.data(), out->y.data(), out->p.data());
    if (bad < n) [[unlikely]] {
      const double* r = raw_.data() + 4 * bad;
      const double x = r[0], y = r[1], t = r[2], p = r[3];
      if (!(x >= 0.0 && x < sensor_.width_px && y >= 0.0 && y < sensor_.height_px && std::abs(t) < kMaxAbsSeconds &&
            !std::isnan(p))) {
        fail(row0 + bad, x, y, t, p);
      }
      throw DataError(fmt::format("{} row {}: pixel ({}, {}) is not integer-valued", where_, row0 + bad, x, y));
    }
    out->size = n;
  }

 private:
  [[noreturn]] void fail(std::uint64_t row, double x, double y, double t, double p) const {
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(t) || std::isnan(p)) {
      throw DataError(
          fmt::format("{} row {}: non-finite value in [x, y, t, p] = [{}, {}, {}, {}]", where_, row, x, y, t, p));
    }
    if (!(std::abs(t) < kMaxAbsSeconds)) {
      throw DataError(fmt::format("{} row {}: t = {} s is out of range", where_, row, t));
    }
    throw DataError(fmt::format("{} row {}: event at ({}, {}) is outside the {}x{} sensor", where_, row, x, y,
                                sensor_.width_px, sensor_.height_px));
  }

  std::shared_ptr<h5::Hid> file_;
  fs::path path_;
  std::string name_;
  SensorSize sensor_;
  std::size_t block_rows_;
  h5::Hid dset_;
  std::uint64_t rows_ = 0;
  std::vector<double> raw_;
};

// ---------------------------------------------------------------------------------------------------
// DSEC: events/{x,y,t,p} 1-D integer arrays, t_offset, ms_to_idx.

class DsecCameraFile final : public CameraFile {
 public:
  DsecCameraFile(const fs::path& path, SensorSize sensor, std::size_t block_rows, std::size_t cache_bytes)
      : path_(path), sensor_(sensor) {
    where_ = fmt::format("{}: dataset /events/t", path_.string());
    file_ = h5::open_file(path_);
    static constexpr const char* kNames[4] = {"/events/x", "/events/y", "/events/t", "/events/p"};
    hsize_t chunk = 0;
    std::size_t max_type = 1;
    for (int i = 0; i < 4; ++i) {
      h5::Hid d = h5::open_dataset(file_.get(), path_, kNames[i]);
      const h5::DatasetShape s = h5::shape_of(d.get());
      if (s.type_class != H5T_INTEGER || s.dims.size() != 1) {
        throw IoError(
            fmt::format("{}: dataset {} is {}, expected a 1-D integer array", path_.string(), kNames[i], s.describe()));
      }
      if (i == 0) {
        rows_ = s.dims[0];
        xy_direct_ = !s.is_signed && s.type_size <= 2;
      } else if (s.dims[0] != rows_) {
        throw IoError(fmt::format("{}: dataset {} has {} rows but /events/x has {}", path_.string(), kNames[i],
                                  s.dims[0], rows_));
      }
      if (i == 1) xy_direct_ = xy_direct_ && !s.is_signed && s.type_size <= 2;
      // The official files: t uint32, p uint8. Read as such (no HDF5 conversion pass) and widen here.
      if (i == 2) t_u32_ = !s.is_signed && s.type_size == 4;
      if (i == 3) p_u8_ = !s.is_signed && s.type_size == 1;
      h5::require_filters(d.get(), path_, kNames[i]);
      chunk = std::max(chunk, h5::chunk_rows(d.get()));
      max_type = std::max(max_type, s.type_size);
    }
    block_rows_ = std::max<std::size_t>(1, block_rows);
    if (chunk > 0) block_rows_ = static_cast<std::size_t>((block_rows_ + chunk - 1) / chunk * chunk);
    // A chunk cache holding a few chunks of each array (the default 1 MiB may hold none).
    h5::Hid dapl(H5Pcreate(H5P_DATASET_ACCESS));
    const std::size_t bytes =
        cache_bytes > 0 ? cache_bytes
                        : std::max<std::size_t>(4 * static_cast<std::size_t>(chunk) * max_type, std::size_t{1} << 20);
    H5Pset_chunk_cache(dapl.get(), 12421, bytes, 1.0);
    x_ = h5::open_dataset(file_.get(), path_, kNames[0], dapl.get());
    y_ = h5::open_dataset(file_.get(), path_, kNames[1], dapl.get());
    t_ = h5::open_dataset(file_.get(), path_, kNames[2], dapl.get());
    p_ = h5::open_dataset(file_.get(), path_, kNames[3], dapl.get());
    if (h5::exists(file_.get(), "/t_offset")) {
      h5::DatasetShape s;
      const auto v = h5::read_all_i64(file_.get(), path_, "/t_offset", &s);
      if (v.size() != 1 || s.type_class != H5T_INTEGER) {
        throw IoError(
            fmt::format("{}: dataset /t_offset is {}, expected an integer scalar", path_.string(), s.describe()));
      }
      t_offset_us_ = v[0];
    }
    if (h5::exists(file_.get(), "/ms_to_idx")) {
      h5::DatasetShape s;
      ms_to_idx_ = h5::read_all_i64(file_.get(), path_, "/ms_to_idx", &s);
      if (s.type_class != H5T_INTEGER || s.dims.size() != 1) {
        throw IoError(
            fmt::format("{}: dataset /ms_to_idx is {}, expected a 1-D integer array", path_.string(), s.describe()));
      }
      for (std::size_t i = 0; i < ms_to_idx_.size(); ++i) {
        if (ms_to_idx_[i] < 0 || static_cast<std::uint64_t>(ms_to_idx_[i]) > rows_ ||
            (i > 0 && ms_to_idx_[i] < ms_to_idx_[i - 1])) {
          throw IoError(fmt::format("{}: dataset /ms_to_idx entry {} = {} is not a non-decreasing index in [0, {}]",
                                    path_.string(), i, ms_to_idx_[i], rows_));
        }
      }
    }
    if (!xy_direct_) scratch_.resize(block_rows_);
    if (t_u32_) t_scratch_.resize(block_rows_);
  }

  std::uint64_t rows() const noexcept override { return rows_; }
  std::size_t block_rows() const noexcept override { return block_rows_; }

  std::int64_t time_at(std::uint64_t row) override {
    std::int64_t t = 0;
    h5::read_hyperslab(t_.get(), H5T_NATIVE_INT64, {row}, {1}, &t, path_, "/events/t");
    return t + t_offset_us_;
  }

  std::uint64_t lower_bound(std::int64_t t_us) override {
    const std::int64_t rel = t_us - t_offset_us_;
    if (!ms_to_idx_.empty() && rel >= 0) {
      const auto ms = static_cast<std::uint64_t>(rel / 1000);
      if (ms < ms_to_idx_.size()) {
        const auto lo = static_cast<std::uint64_t>(ms_to_idx_[ms]);
        const auto hi = ms + 1 < ms_to_idx_.size() ? static_cast<std::uint64_t>(ms_to_idx_[ms + 1]) : rows_;
        const std::uint64_t r = binary_search_rows(*this, lo, hi, t_us);
        // Trust the index only if it brackets the answer (it is not checked row by row at open).
        if ((r == 0 || time_at(r - 1) < t_us) && (r == rows_ || time_at(r) >= t_us)) return r;
      }
    }
    return binary_search_rows(*this, 0, rows_, t_us);
  }

  void load(std::uint64_t row0, std::size_t n, Block* out) override {
    std::int64_t* t = out->t.data();
    std::int8_t* p = out->p.data();
    const std::int64_t off = t_offset_us_;
    if (t_u32_) {
      h5::read_hyperslab(t_.get(), H5T_NATIVE_UINT32, {row0}, {n}, t_scratch_.data(), path_, "/events/t");
      const std::uint32_t* u = t_scratch_.data();
      for (std::size_t k = 0; k < n; ++k) t[k] = static_cast<std::int64_t>(u[k]) + off;
    } else {
      h5::read_hyperslab(t_.get(), H5T_NATIVE_INT64, {row0}, {n}, t, path_, "/events/t");
      for (std::size_t k = 0; k < n; ++k) t[k] += off;
    }
    if (p_u8_) {
      // uint8 read into the int8 column, then the sign test on the unsigned value (what the saturating
      // uint8 -> int8 conversion of HDF5 kept: 0 -> -1, 1..255 -> +1).
      h5::read_hyperslab(p_.get(), H5T_NATIVE_UINT8, {row0}, {n}, p, path_, "/events/p");
      for (std::size_t k = 0; k < n; ++k) {
        p[k] = static_cast<std::uint8_t>(p[k]) > 0 ? std::int8_t{1} : std::int8_t{-1};
      }
    } else {
      h5::read_hyperslab(p_.get(), H5T_NATIVE_INT8, {row0}, {n}, p, path_, "/events/p");
      for (std::size_t k = 0; k < n; ++k) p[k] = p[k] > 0 ? std::int8_t{1} : std::int8_t{-1};
    }
    load_xy(x_.get(), "/events/x", row0, n, out->x.data(), sensor_.width_px);
    load_xy(y_.get(), "/events/y", row0, n, out->y.data(), sensor_.height_px);
    out->size = n;
  }

 private:
  void load_xy(hid_t d, const char* name, std::uint64_t row0, std::size_t n, std::uint16_t* out, int limit) {
    const char* axis = name[8] == 'x' ? "x" : "y";
    if (xy_direct_) {
      h5::read_hyperslab(d, H5T_NATIVE_UINT16, {row0}, {n}, out, path_, name);
      std::uint16_t max_v = 0;
      for (std::size_t k = 0; k < n; ++k) max_v = std::max(max_v, out[k]);
      if (max_v >= limit) [[unlikely]] {
        for (std::size_t k = 0; k < n; ++k) {
          if (out[k] >= limit) {
            throw DataError(fmt::format("{}: dataset {} row {}: {} = {} is outside the {}x{} sensor", path_.string(),
                                        name, row0 + k, axis, out[k], sensor_.width_px, sensor_.height_px));
          }
        }
      }
      return;
    }
    h5::read_hyperslab(d, H5T_NATIVE_INT64, {row0}, {n}, scratch_.data(), path_, name);
    for (std::size_t k = 0; k < n; ++k) {
      const std::int64_t v = scratch_[k];
      if (v < 0 || v >= limit) [[unlikely]] {
        throw DataError(fmt::format("{}: dataset {} row {}: {} = {} is outside the {}x{} sensor", path_.string(), name,
                                    row0 + k, axis, v, sensor_.width_px, sensor_.height_px));
      }
      out[k] = static_cast<std::uint16_t>(v);
    }
  }

  fs::path path_;
  SensorSize sensor_;
  h5::Hid file_;
  h5::Hid x_, y_, t_, p_;
  std::uint64_t rows_ = 0;
  std::size_t block_rows_ = 0;
  bool xy_direct_ = false;
  bool t_u32_ = false;  // /events/t is uint32 (read without conversion into t_scratch_)
  bool p_u8_ = false;   // /events/p is uint8
  std::vector<std::uint32_t> t_scratch_;
  std::int64_t t_offset_us_ = 0;
  std::vector<std::int64_t> ms_to_idx_;
  std::vector<std::int64_t> scratch_;
};

// ---------------------------------------------------------------------------------------------------

class Hdf5StereoSource final : public StereoEventSource {
 public:
  Hdf5StereoSource(SequenceInfo info, std::unique_ptr<CameraFile> left, std::unique_ptr<CameraFile> right,
                   UnsortedPolicy policy, const std::optional<TimeWindow>& selection)
      : info_(std::move(info)), left_(std::move(left), policy), right_(std::move(right), policy) {
    std::int64_t lo = std::numeric_limits<std::int64_t>::max();
    std::int64_t hi = std::numeric_limits<std::int64_t>::min();
    for (CameraStream* s : {&left_, &right_}) {
      CameraFile& f = s->file();
      if (f.rows() == 0) continue;
      lo = std::min(lo, f.time_at(0));
      hi = std::max(hi, f.time_at(f.rows() - 1) + 1);
    }
    TimeWindow span = lo < hi ? TimeWindow{lo, hi} : TimeWindow{0, 0};
    if (selection) {
      span.begin_us = std::max(span.begin_us, selection->begin_us);
      span.end_us = std::min(span.end_us, selection->end_us);
      if (span.end_us < span.begin_us) span.end_us = span.begin_us;
    }
    info_.span = span;
    if (!span.empty()) {
      info_.num_left = count(left_.file(), span);
      info_.num_right = count(right_.file(), span);
    }
  }

  const SequenceInfo& info() const noexcept override { return info_; }

  bool read(const TimeWindow& window, StereoEventChunk* out) override {
    ESVO_CHECK(window.begin_us >= last_end_us_ && window.end_us >= window.begin_us)
        << "windows must be requested in increasing, non-overlapping order";
    last_end_us_ = window.end_us;
    out->window = window;
    out->left.clear();
    out->right.clear();
    if (window.begin_us >= info_.span.end_us) return false;
    if (!started_) {
      left_.start(info_.span.begin_us);
      right_.start(info_.span.begin_us);
      started_ = true;
    }
    const TimeWindow w{std::max(window.begin_us, info_.span.begin_us), std::min(window.end_us, info_.span.end_us)};
    if (w.empty()) return true;
    left_.read(w, &out->left);
    right_.read(w, &out->right);
    return true;
  }

  SourceCounters counters() const noexcept override {
    SourceCounters c;
    c.dropped_unsorted = left_.dropped() + right_.dropped();
    return c;
  }

 private:
  static std::uint64_t count(CameraFile& f, const TimeWindow& span) {
    if (f.rows() == 0) return 0;
    const std::uint64_t b = f.lower_bound(span.begin_us);
    const std::uint64_t e = f.lower_bound(span.end_us);
    return e > b ? e - b : 0;
  }

  SequenceInfo info_;
  CameraStream left_, right_;
  bool started_ = false;
  std::int64_t last_end_us_ = std::numeric_limits<std::int64_t>::min();
};

}  // namespace

std::unique_ptr<StereoEventSource> open_mvsec_events(const MvsecEventsOptions& o) {
  auto file = std::make_shared<h5::Hid>(h5::open_file(o.file));
  auto left = std::make_unique<MvsecCameraFile>(file, o.file, "/davis/left/events", o.sensor, o.block_rows);
  auto right = std::make_unique<MvsecCameraFile>(file, o.file, "/davis/right/events", o.sensor, o.block_rows);
  SequenceInfo info;
  info.sensor = o.sensor;
  info.description = o.description.empty() ? "mvsec:" + o.file.string() : o.description;
  return std::make_unique<Hdf5StereoSource>(std::move(info), std::move(left), std::move(right), o.unsorted_policy,
                                            o.selection);
}

std::unique_ptr<StereoEventSource> open_dsec_events(const DsecEventsOptions& o) {
  auto left = std::make_unique<DsecCameraFile>(o.left_file, o.sensor, o.block_rows, o.chunk_cache_bytes);
  auto right = std::make_unique<DsecCameraFile>(o.right_file, o.sensor, o.block_rows, o.chunk_cache_bytes);
  SequenceInfo info;
  info.sensor = o.sensor;
  info.description =
      o.description.empty() ? "dsec:" + o.left_file.parent_path().parent_path().parent_path().string() : o.description;
  return std::make_unique<Hdf5StereoSource>(std::move(info), std::move(left), std::move(right), o.unsorted_policy,
                                            o.selection);
}

}  // namespace esvo::io
