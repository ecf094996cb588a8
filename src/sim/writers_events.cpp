// Streaming event writers of the MVSEC and DSEC layouts.

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "esvo/io/atomic_file.hpp"
#include "esvo/sim/writers.hpp"
#include "h5_detail.hpp"

namespace esvo::sim {
namespace fs = std::filesystem;
namespace {

// ---------------------------------------------------------------------------------------------
// MVSEC: spool (t_us, x, y, p) records per camera, then copy into the contiguous (N,4) dataset.
struct SpoolRecord {
  std::int64_t t_us;
  std::uint16_t x, y;
  std::int8_t p;
  std::uint8_t pad[3];
};
static_assert(sizeof(SpoolRecord) == 16);

class MvsecWriter final : public SequenceWriter {
 public:
  MvsecWriter(fs::path dir, std::string name, const RigCalibration& rig, std::int64_t t0_us)
      : dir_(std::move(dir)), name_(std::move(name)), rig_(rig), t0_us_(t0_us) {
    for (int c = 0; c < 2; ++c) {
      spool_path_[c] = dir_ / fmt::format(".{}_{}.events.spool", name_, c == 0 ? "left" : "right");
      spool_[c].open(spool_path_[c], std::ios::binary | std::ios::trunc);
      if (!spool_[c]) throw IoError(fmt::format("{}: cannot create the event spool file", spool_path_[c].string()));
    }
  }
  ~MvsecWriter() override {
    for (int c = 0; c < 2; ++c) {
      spool_[c].close();
      std::error_code ec;
      fs::remove(spool_path_[c], ec);
    }
  }

  void write(const EventChunk& left, const EventChunk& right) override {
    spool(0, left);
    spool(1, right);
  }

  [[nodiscard]] std::int64_t time_origin_us() const noexcept override { return t0_us_; }

  void finish(const std::vector<std::int64_t>& gt_t_us, const std::vector<SE3>& gt_poses) override {
    const fs::path data = dir_ / (name_ + "_data.hdf5");
    const auto temp = h5::temp_path(data);
    {
      h5::Handle f = h5::create_file(temp);
      h5::Handle davis = h5::create_group(f.get(), "davis", data.string());
      for (int c = 0; c < 2; ++c) {
        spool_[c].close();
        if (!spool_[c]) throw IoError(fmt::format("{}: writing the event spool failed", spool_path_[c].string()));
        h5::Handle g = h5::create_group(davis.get(), c == 0 ? "left" : "right", data.string());
        copy_events(g.get(), c, data.string());
      }
    }
    h5::commit(temp, data);
    std::vector<std::int64_t> t_abs;
    t_abs.reserve(gt_t_us.size());
    for (std::int64_t t : gt_t_us) t_abs.push_back(t + t0_us_);
    write_mvsec_gt(dir_ / (name_ + "_gt.hdf5"), t_abs, gt_poses);
    io::write_file_atomic(dir_ / fmt::format("camchain-imucam-{}.yaml", name_), mvsec_camchain_yaml(rig_));
    const StereoRig& r = rig_.rig;
    for (int c = 0; c < 2; ++c) {
      const CameraModel& cam = c == 0 ? r.left : r.right;
      const SO3& R = c == 0 ? r.R_rect_left : r.R_rect_right;
      const char* side = c == 0 ? "left" : "right";
      io::write_file_atomic(dir_ / fmt::format("{}_{}_x_map.txt", name_, side), mvsec_map_text(cam, R, r.K_rect, true));
      io::write_file_atomic(dir_ / fmt::format("{}_{}_y_map.txt", name_, side),
                            mvsec_map_text(cam, R, r.K_rect, false));
    }
  }

 private:
  void spool(int c, const EventChunk& e) {
    buffer_.resize(e.size());
    for (std::size_t i = 0; i < e.size(); ++i) buffer_[i] = {e.t_us[i], e.x[i], e.y[i], e.polarity[i], {0, 0, 0}};
    spool_[c].write(reinterpret_cast<const char*>(buffer_.data()),
                    static_cast<std::streamsize>(buffer_.size() * sizeof(SpoolRecord)));
    count_[c] += e.size();
  }

  void copy_events(hid_t group, int c, const std::string& file) {
    const auto n = static_cast<hsize_t>(count_[c]);
    const hsize_t dims[2] = {n, 4};
    h5::Handle space = h5::check(H5Screate_simple(2, dims, nullptr), H5Sclose, "H5Screate");
    h5::Handle dcpl = h5::dataset_plist();
    h5::check(H5Pset_layout(dcpl.get(), H5D_CONTIGUOUS), "H5Pset_layout");
    h5::Handle ds =
        h5::check(H5Dcreate2(group, "events", H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                  H5Dclose, fmt::format("{}: cannot create events dataset", file));
    std::ifstream in(spool_path_[c], std::ios::binary);
    if (!in) throw IoError(fmt::format("{}: cannot reopen the event spool", spool_path_[c].string()));
    constexpr hsize_t kBlock = 1U << 20U;
    std::vector<SpoolRecord> rec;
    std::vector<double> rows;
    for (hsize_t done = 0; done < n;) {
      const hsize_t m = std::min(kBlock, n - done);
      rec.resize(m);
      in.read(reinterpret_cast<char*>(rec.data()), static_cast<std::streamsize>(m * sizeof(SpoolRecord)));
      if (!in) throw IoError(fmt::format("{}: short read of the event spool", spool_path_[c].string()));
      rows.resize(m * 4);
      for (hsize_t i = 0; i < m; ++i) {
        rows[i * 4 + 0] = rec[i].x;
        rows[i * 4 + 1] = rec[i].y;
        rows[i * 4 + 2] = static_cast<double>(rec[i].t_us + t0_us_) / 1e6;
        rows[i * 4 + 3] = rec[i].p > 0 ? 1.0 : -1.0;
      }
      const hsize_t off[2] = {done, 0}, cnt[2] = {m, 4};
      h5::Handle fs_ = h5::check(H5Dget_space(ds.get()), H5Sclose, "H5Dget_space");
      h5::check(H5Sselect_hyperslab(fs_.get(), H5S_SELECT_SET, off, nullptr, cnt, nullptr), "H5Sselect_hyperslab");
      h5::Handle ms = h5::check(H5Screate_simple(2, cnt, nullptr), H5Sclose, "H5Screate");
      h5::check(H5Dwrite(ds.get(), H5T_NATIVE_DOUBLE, ms.get(), fs_.get(), H5P_DEFAULT, rows.data()),
                fmt::format("{}: cannot write events", file));
      done += m;
    }
  }

  fs::path dir_;
  std::string name_;
  RigCalibration rig_;
  std::int64_t t0_us_;
  fs::path spool_path_[2];
  std::ofstream spool_[2];
  std::uint64_t count_[2] = {0, 0};
  std::vector<SpoolRecord> buffer_;
};

// ---------------------------------------------------------------------------------------------
// DSEC: extendible Blosc-zstd datasets, appended in whole chunks while the simulation runs.
constexpr hsize_t kDsecChunk = 1U << 17U;
constexpr unsigned kBloscFilter = 32001;

class DsecEventFile {
 public:
  DsecEventFile(fs::path target, std::int64_t t_offset_us) : target_(std::move(target)), t_offset_us_(t_offset_us) {
    temp_ = h5::temp_path(target_);
    file_ = h5::create_file(temp_);
    events_ = h5::create_group(file_.get(), "events", target_.string());
    x_ = create("x", H5T_STD_U16LE);
    y_ = create("y", H5T_STD_U16LE);
    p_ = create("p", H5T_STD_U8LE);
    t_ = create("t", H5T_STD_U32LE);
  }
  // Closes every HDF5 handle, datasets before the file.
  void close_handles() {
    x_.reset();
    y_.reset();
    p_.reset();
    t_.reset();
    events_.reset();
    file_.reset();
  }
  ~DsecEventFile() {
    if (!committed_) {
      close_handles();
      std::error_code ec;
      fs::remove(temp_, ec);
    }
  }

  void append(const EventChunk& e) {
    for (std::size_t i = 0; i < e.size(); ++i) {
      const std::int64_t t = e.t_us[i];
      if (t < 0 || t > 0xffffffffLL)
        throw DataError(fmt::format("{}: event time {} µs does not fit uint32", target_.string(), t));
      while (next_ms_ * 1000 <= t) {
        ms_to_idx_.push_back(written_ + bx_.size());
        ++next_ms_;
      }
      bx_.push_back(e.x[i]);
      by_.push_back(e.y[i]);
      bp_.push_back(e.polarity[i] > 0 ? 1 : 0);
      bt_.push_back(static_cast<std::uint32_t>(t));
    }
    if (bx_.size() >= kDsecChunk) flush(false);
  }

  void finish(std::int64_t duration_us) {
    flush(true);
    const std::int64_t last_ms = (duration_us + 999) / 1000;
    while (next_ms_ <= last_ms) {
      ms_to_idx_.push_back(written_);
      ++next_ms_;
    }
    h5::write_dataset(file_.get(), "ms_to_idx", H5T_STD_U64LE, H5T_NATIVE_UINT64, {ms_to_idx_.size()},
                      ms_to_idx_.data(), target_.string());
    {
      h5::Handle space = h5::check(H5Screate(H5S_SCALAR), H5Sclose, "H5Screate");
      h5::Handle dcpl = h5::dataset_plist();
      h5::Handle ds = h5::check(
          H5Dcreate2(file_.get(), "t_offset", H5T_STD_I64LE, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
          H5Dclose, fmt::format("{}: cannot create t_offset", target_.string()));
      h5::check(H5Dwrite(ds.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &t_offset_us_),
                fmt::format("{}: cannot write t_offset", target_.string()));
    }
    close_handles();
    h5::commit(temp_, target_);
    committed_ = true;
  }

 private:
  h5::Handle create(const char* name, hid_t type) {
    const hsize_t dims[1] = {0}, maxdims[1] = {H5S_UNLIMITED}, chunk[1] = {kDsecChunk};
    h5::Handle space = h5::check(H5Screate_simple(1, dims, maxdims), H5Sclose, "H5Screate");
    h5::Handle dcpl = h5::dataset_plist();
    h5::check(H5Pset_chunk(dcpl.get(), 1, chunk), "H5Pset_chunk");
    const unsigned cd[7] = {0, 0, 0, 0, 5, 1, 5};  // clevel 5, byte shuffle, zstd
    h5::check(H5Pset_filter(dcpl.get(), kBloscFilter, H5Z_FLAG_OPTIONAL, 7, cd), "H5Pset_filter(blosc)");
    return h5::check(H5Dcreate2(events_.get(), name, type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT), H5Dclose,
                     fmt::format("{}: cannot create events/{}", target_.string(), name));
  }

  template <typename T>
  void append_to(const h5::Handle& ds, hid_t mem_type, const std::vector<T>& data, std::size_t count) {
    const hsize_t new_size[1] = {written_ + count};
    h5::check(H5Dset_extent(ds.get(), new_size), fmt::format("{}: cannot extend events", target_.string()));
    h5::Handle fsp = h5::check(H5Dget_space(ds.get()), H5Sclose, "H5Dget_space");
    const hsize_t off[1] = {written_}, cnt[1] = {count};
    h5::check(H5Sselect_hyperslab(fsp.get(), H5S_SELECT_SET, off, nullptr, cnt, nullptr), "H5Sselect_hyperslab");
    h5::Handle ms = h5::check(H5Screate_simple(1, cnt, nullptr), H5Sclose, "H5Screate");
    h5::check(H5Dwrite(ds.get(), mem_type, ms.get(), fsp.get(), H5P_DEFAULT, data.data()),
              fmt::format("{}: cannot write events (Blosc filter missing?)", target_.string()));
  }

  // Writes whole chunks (all buffered events when `all`).
  void flush(bool all) {
    const std::size_t count = all ? bx_.size() : (bx_.size() / kDsecChunk) * kDsecChunk;
    if (count == 0) return;
    append_to(x_, H5T_NATIVE_UINT16, bx_, count);
    append_to(y_, H5T_NATIVE_UINT16, by_, count);
    append_to(p_, H5T_NATIVE_UINT8, bp_, count);
    append_to(t_, H5T_NATIVE_UINT32, bt_, count);
    written_ += count;
    bx_.erase(bx_.begin(), bx_.begin() + static_cast<std::ptrdiff_t>(count));
    by_.erase(by_.begin(), by_.begin() + static_cast<std::ptrdiff_t>(count));
    bp_.erase(bp_.begin(), bp_.begin() + static_cast<std::ptrdiff_t>(count));
    bt_.erase(bt_.begin(), bt_.begin() + static_cast<std::ptrdiff_t>(count));
  }

  fs::path target_, temp_;
  std::int64_t t_offset_us_;
  h5::Handle file_, events_, x_, y_, p_, t_;
  std::vector<std::uint16_t> bx_, by_;
  std::vector<std::uint8_t> bp_;
  std::vector<std::uint32_t> bt_;
  std::vector<std::uint64_t> ms_to_idx_;
  std::uint64_t written_ = 0;
  std::int64_t next_ms_ = 0;
  bool committed_ = false;
};

class DsecWriter final : public SequenceWriter {
 public:
  DsecWriter(const fs::path& dir, const RigCalibration& rig, std::int64_t duration_us, std::int64_t t_offset_us)
      : dir_(dir), rig_(rig), duration_us_(duration_us), t_offset_us_(t_offset_us) {
    if (rig.rig.left.distortion() == DistortionModel::Equidistant) {
      throw ConfigError("simulate", {{"--format",
                                      "dsec: the DSEC layout stores radtan cameras, this preset's rig is "
                                      "equidistant (use --format mvsec)"}});
    }
    if (H5Zfilter_avail(kBloscFilter) <= 0) {
      throw IoError(
          "the Blosc HDF5 filter (32001) is not available: install hdf5-filter-plugin-blosc-serial "
          "(or fix HDF5_PLUGIN_PATH)");
    }
    for (const char* side : {"left", "right"}) {
      std::error_code ec;
      fs::create_directories(dir_ / "events" / side, ec);
      if (ec)
        throw IoError(fmt::format("{}: cannot create directory ({})", (dir_ / "events" / side).string(), ec.message()));
    }
    left_ = std::make_unique<DsecEventFile>(dir_ / "events" / "left" / "events.h5", t_offset_us);
    right_ = std::make_unique<DsecEventFile>(dir_ / "events" / "right" / "events.h5", t_offset_us);
  }

  void write(const EventChunk& left, const EventChunk& right) override {
    left_->append(left);
    right_->append(right);
  }

  [[nodiscard]] std::int64_t time_origin_us() const noexcept override { return t_offset_us_; }

  void finish(const std::vector<std::int64_t>& /*gt_t_us*/, const std::vector<SE3>& /*gt_poses*/) override {
    left_->finish(duration_us_);
    right_->finish(duration_us_);
    const StereoRig& r = rig_.rig;
    write_dsec_rectify_map(dir_ / "events" / "left" / "rectify_map.h5", r.left, r.R_rect_left, r.K_rect);
    write_dsec_rectify_map(dir_ / "events" / "right" / "rectify_map.h5", r.right, r.R_rect_right, r.K_rect);
    std::error_code ec;
    fs::create_directories(dir_ / "calibration", ec);
    if (ec)
      throw IoError(fmt::format("{}: cannot create directory ({})", (dir_ / "calibration").string(), ec.message()));
    io::write_file_atomic(dir_ / "calibration" / "cam_to_cam.yaml", dsec_cam_to_cam_yaml(rig_));
  }

 private:
  fs::path dir_;
  RigCalibration rig_;
  std::int64_t duration_us_;
  std::int64_t t_offset_us_;
  std::unique_ptr<DsecEventFile> left_, right_;
};

}  // namespace

std::unique_ptr<SequenceWriter> make_mvsec_writer(const fs::path& dir, const std::string& name,
                                                  const RigCalibration& rig, std::int64_t t0_us) {
  return std::make_unique<MvsecWriter>(dir, name, rig, t0_us);
}

std::unique_ptr<SequenceWriter> make_dsec_writer(const fs::path& dir, const RigCalibration& rig,
                                                 std::int64_t duration_us, std::int64_t t_offset_us) {
  return std::make_unique<DsecWriter>(dir, rig, duration_us, t_offset_us);
}

}  // namespace esvo::sim
