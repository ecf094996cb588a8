// Layout of the simulated MVSEC and DSEC files, read back with the HDF5 C API (the io readers are
// tested against these files separately), and byte-identical regeneration.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "esvo/io/trajectory_io.hpp"
#include "esvo/sim/generate.hpp"
#include "esvo/sim/presets.hpp"
#include "support/temp_dir.hpp"

namespace esvo::sim {
namespace {
namespace fs = std::filesystem;

struct H5 {
  hid_t id;
  herr_t (*close)(hid_t);
  ~H5() {
    if (id >= 0) close(id);
  }
};

std::vector<hsize_t> dims_of(hid_t ds) {
  H5 sp{H5Dget_space(ds), H5Sclose};
  const int rank = H5Sget_simple_extent_ndims(sp.id);
  std::vector<hsize_t> d(static_cast<std::size_t>(std::max(rank, 0)));
  H5Sget_simple_extent_dims(sp.id, d.data(), nullptr);
  return d;
}

template <typename T>
std::vector<T> read_all(hid_t file, const char* path, hid_t mem_type) {
  H5 ds{H5Dopen2(file, path, H5P_DEFAULT), H5Dclose};
  EXPECT_GE(ds.id, 0) << path;
  if (ds.id < 0) return {};
  std::size_t n = 1;
  for (hsize_t d : dims_of(ds.id)) n *= d;
  std::vector<T> out(n);
  if (n > 0) {
    EXPECT_GE(H5Dread(ds.id, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), 0) << path;
  }
  return out;
}

// Stored type class, size and signedness of a dataset.
struct TypeInfo {
  H5T_class_t cls;
  std::size_t size;
  H5T_sign_t sign;
};
TypeInfo type_of(hid_t file, const char* path) {
  H5 ds{H5Dopen2(file, path, H5P_DEFAULT), H5Dclose};
  H5 t{H5Dget_type(ds.id), H5Tclose};
  const H5T_class_t cls = H5Tget_class(t.id);
  return {cls, H5Tget_size(t.id), cls == H5T_INTEGER ? H5Tget_sign(t.id) : H5T_SGN_ERROR};
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

GenerateSummary generate(const std::string& preset, double duration_s, std::uint64_t seed, OutputFormat format,
                         const fs::path& dir, bool with_noise = false) {
  GenerateRequest req;
  req.preset = preset;
  req.options = preset_options(preset, duration_s, seed);
  if (with_noise) {
    req.options.events.noise_rate_hz = 1.0;
    req.options.events.num_hot_pixels = 3;
  }
  req.seed = seed;
  req.format = format;
  req.name = "seq";
  req.output_dir = dir;
  return generate_sequence(req);
}

Mat4 yaml_mat(const YAML::Node& n) {
  Mat4 M = Mat4::Identity();
  for (std::size_t r = 0; r < n.size(); ++r) {
    for (std::size_t c = 0; c < n[r].size(); ++c) M(static_cast<int>(r), static_cast<int>(c)) = n[r][c].as<double>();
  }
  return M;
}

TEST(SimWriters, MvsecLayout) {
  test::TempDir tmp("sim_mvsec");
  const GenerateSummary s = generate("tiny_mvsec", 0.25, 3, OutputFormat::Mvsec, tmp.path());
  ASSERT_GT(s.stats.events_left, 1000U);
  const auto json = nlohmann::json::parse(read_text(tmp / "sim.json"));
  EXPECT_EQ(json["counts"]["left"].get<std::uint64_t>(), s.stats.events_left);

  H5 f{H5Fopen((tmp / "seq_data.hdf5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
  ASSERT_GE(f.id, 0);
  for (const char* side : {"left", "right"}) {
    const std::string path = std::string("/davis/") + side + "/events";
    H5 ds{H5Dopen2(f.id, path.c_str(), H5P_DEFAULT), H5Dclose};
    ASSERT_GE(ds.id, 0) << path;
    const auto d = dims_of(ds.id);
    ASSERT_EQ(d.size(), 2U);
    EXPECT_EQ(d[1], 4U);
    EXPECT_EQ(d[0], side[0] == 'l' ? s.stats.events_left : s.stats.events_right);
    const TypeInfo ti = type_of(f.id, path.c_str());
    EXPECT_EQ(ti.cls, H5T_FLOAT);
    EXPECT_EQ(ti.size, 8U);
    H5 pl{H5Dget_create_plist(ds.id), H5Pclose};
    EXPECT_EQ(H5Pget_layout(pl.id), H5D_CONTIGUOUS);
    const auto ev = read_all<double>(f.id, path.c_str(), H5T_NATIVE_DOUBLE);
    std::int64_t prev = 0;
    for (std::size_t i = 0; i < ev.size(); i += 4) {
      const double x = ev[i], y = ev[i + 1], t = ev[i + 2], p = ev[i + 3];
      ASSERT_TRUE(x == std::floor(x) && x >= 0 && x < 346) << i;
      ASSERT_TRUE(y == std::floor(y) && y >= 0 && y < 260) << i;
      ASSERT_TRUE(p == 1.0 || p == -1.0) << i;
      const std::int64_t t_us = std::llround(t * 1e6);
      // Unix seconds around 1.5e9, exact µs after rounding, sorted, inside the sequence.
      ASSERT_GE(t_us, kMvsecStartUs);
      ASSERT_LE(t_us, kMvsecStartUs + 250'000);
      ASSERT_GE(t_us, prev) << "unsorted at row " << i / 4;
      prev = t_us;
    }
  }
  // Ground truth: (N,4,4) T_world_cam at 100 Hz, equal to groundtruth.tum.
  H5 g{H5Fopen((tmp / "seq_gt.hdf5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
  ASSERT_GE(g.id, 0);
  const auto pose = read_all<double>(g.id, "/davis/left/pose", H5T_NATIVE_DOUBLE);
  const auto ts = read_all<double>(g.id, "/davis/left/pose_ts", H5T_NATIVE_DOUBLE);
  {
    H5 ds{H5Dopen2(g.id, "/davis/left/pose", H5P_DEFAULT), H5Dclose};
    EXPECT_EQ(dims_of(ds.id), (std::vector<hsize_t>{ts.size(), 4, 4}));
  }
  const io::Trajectory tum = io::read_tum(tmp / "groundtruth.tum");
  ASSERT_EQ(tum.size(), ts.size());
  ASSERT_EQ(ts.size(), 26U);  // 0.25 s at 100 Hz, both ends
  for (std::size_t k = 0; k < ts.size(); ++k) {
    EXPECT_EQ(std::llround(ts[k] * 1e6), kMvsecStartUs + static_cast<std::int64_t>(k) * 10'000);
    EXPECT_EQ(tum.t_ns[k], (kMvsecStartUs + static_cast<std::int64_t>(k) * 10'000) * 1000);
    Mat4 M;
    for (int i = 0; i < 16; ++i) M(i / 4, i % 4) = pose[k * 16 + static_cast<std::size_t>(i)];
    EXPECT_NEAR((M.topRightCorner<3, 1>() - tum.poses[k].translation()).norm(), 0.0, 1e-8);
    EXPECT_NEAR((M.topLeftCorner<3, 3>() - tum.poses[k].rotation_matrix()).norm(), 0.0, 1e-7);
    EXPECT_EQ(M.row(3), Eigen::RowVector4d(0, 0, 0, 1));
  }
  // Camchain: Kalibr keys, consistent rectification, projection matrices.
  const YAML::Node cc = YAML::LoadFile((tmp / "camchain-imucam-seq.yaml").string());
  for (const char* cam : {"cam0", "cam1"}) {
    EXPECT_EQ(cc[cam]["camera_model"].as<std::string>(), "pinhole");
    EXPECT_EQ(cc[cam]["distortion_model"].as<std::string>(), "equidistant");
    EXPECT_EQ(cc[cam]["distortion_coeffs"].size(), 4U);
    EXPECT_EQ(cc[cam]["intrinsics"].size(), 4U);
    EXPECT_EQ(cc[cam]["resolution"][0].as<int>(), 346);
    EXPECT_EQ(cc[cam]["resolution"][1].as<int>(), 260);
  }
  const Mat4 T10 = yaml_mat(cc["cam1"]["T_cn_cnm1"]);
  const Mat3 R0 = yaml_mat(cc["cam0"]["rectification_matrix"]).topLeftCorner<3, 3>();
  const Mat3 R1 = yaml_mat(cc["cam1"]["rectification_matrix"]).topLeftCorner<3, 3>();
  EXPECT_LT((R1 * T10.topLeftCorner<3, 3>() * R0.transpose() - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-6);
  const Vec3 t_rect = R1 * T10.topRightCorner<3, 1>();
  const double focal = cc["cam1"]["projection_matrix"][0][0].as<double>();
  EXPECT_NEAR(-cc["cam1"]["projection_matrix"][0][3].as<double>() / focal, -t_rect.x(), 1e-6);
  EXPECT_NEAR(t_rect.y(), 0.0, 1e-6);
  // Maps: 260 lines x 346 values, equal to rectify_point of the raw pixel.
  const RigCalibration rig = make_rig(RigOptions{});
  for (int side = 0; side < 2; ++side) {
    for (int axis = 0; axis < 2; ++axis) {
      const std::string file =
          std::string("seq_") + (side == 0 ? "left" : "right") + (axis == 0 ? "_x" : "_y") + "_map.txt";
      std::ifstream in(tmp / file);
      std::string line;
      int rows = 0;
      while (std::getline(in, line)) {
        std::istringstream ls(line);
        double v = 0.0;
        int cols = 0;
        while (ls >> v) {
          if (cols % 37 == 0 && rows % 23 == 0) {
            const CameraModel& cam = side == 0 ? rig.rig.left : rig.rig.right;
            const SO3& R = side == 0 ? rig.rig.R_rect_left : rig.rig.R_rect_right;
            const auto p = rectify_point(cam, R, rig.rig.K_rect, Vec2(cols, rows));
            ASSERT_TRUE(p.has_value());
            EXPECT_NEAR(v, axis == 0 ? p->x() : p->y(), 0.5e-4 + 1e-9) << file << " " << rows << "," << cols;
          }
          ++cols;
        }
        EXPECT_EQ(cols, 346) << file << " line " << rows;
        ++rows;
      }
      EXPECT_EQ(rows, 260) << file;
    }
  }
}

TEST(SimWriters, DsecLayout) {
  test::TempDir tmp("sim_dsec");
  const GenerateSummary s = generate("tiny_dsec", 0.03, 5, OutputFormat::Dsec, tmp.path());
  ASSERT_GT(s.stats.events_left, 1000U);
  for (const char* side : {"left", "right"}) {
    const fs::path ev_path = tmp / "events" / side / "events.h5";
    H5 f{H5Fopen(ev_path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
    ASSERT_GE(f.id, 0) << ev_path;
    const TypeInfo tx = type_of(f.id, "/events/x"), ty = type_of(f.id, "/events/y"), tp = type_of(f.id, "/events/p"),
                   tt = type_of(f.id, "/events/t"), tm = type_of(f.id, "/ms_to_idx"), to = type_of(f.id, "/t_offset");
    EXPECT_TRUE(tx.cls == H5T_INTEGER && tx.size == 2 && tx.sign == H5T_SGN_NONE);
    EXPECT_TRUE(ty.cls == H5T_INTEGER && ty.size == 2 && ty.sign == H5T_SGN_NONE);
    EXPECT_TRUE(tp.cls == H5T_INTEGER && tp.size == 1 && tp.sign == H5T_SGN_NONE);
    EXPECT_TRUE(tt.cls == H5T_INTEGER && tt.size == 4 && tt.sign == H5T_SGN_NONE);
    EXPECT_TRUE(tm.cls == H5T_INTEGER && tm.size == 8 && tm.sign == H5T_SGN_NONE);
    EXPECT_TRUE(to.cls == H5T_INTEGER && to.size == 8 && to.sign == H5T_SGN_2);
    {
      H5 ds{H5Dopen2(f.id, "/events/t", H5P_DEFAULT), H5Dclose};
      H5 pl{H5Dget_create_plist(ds.id), H5Pclose};
      ASSERT_EQ(H5Pget_layout(pl.id), H5D_CHUNKED);
      hsize_t chunk = 0;
      H5Pget_chunk(pl.id, 1, &chunk);
      EXPECT_EQ(chunk, 1U << 17U);
      ASSERT_EQ(H5Pget_nfilters(pl.id), 1);
      unsigned flags = 0;
      std::size_t ncd = 8;
      unsigned cd[8] = {};
      char name[64];
      const H5Z_filter_t id = H5Pget_filter2(pl.id, 0, &flags, &ncd, cd, sizeof name, name, nullptr);
      EXPECT_EQ(id, 32001);
      ASSERT_EQ(ncd, 7U);
      EXPECT_EQ(cd[4], 5U);  // clevel
      EXPECT_EQ(cd[5], 1U);  // shuffle
      EXPECT_EQ(cd[6], 5U);  // zstd
      H5 sp{H5Dget_space(ds.id), H5Sclose};
      EXPECT_EQ(H5Sget_simple_extent_ndims(sp.id), 1);
    }
    std::int64_t t_offset = 0;
    {
      H5 ds{H5Dopen2(f.id, "/t_offset", H5P_DEFAULT), H5Dclose};
      H5 sp{H5Dget_space(ds.id), H5Sclose};
      EXPECT_EQ(H5Sget_simple_extent_type(sp.id), H5S_SCALAR);
      ASSERT_GE(H5Dread(ds.id, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &t_offset), 0);
    }
    EXPECT_EQ(t_offset, kDsecTimeOffsetUs);
    const auto x = read_all<std::uint16_t>(f.id, "/events/x", H5T_NATIVE_UINT16);
    const auto y = read_all<std::uint16_t>(f.id, "/events/y", H5T_NATIVE_UINT16);
    const auto pol = read_all<std::uint8_t>(f.id, "/events/p", H5T_NATIVE_UINT8);
    const auto t = read_all<std::uint32_t>(f.id, "/events/t", H5T_NATIVE_UINT32);
    const auto idx = read_all<std::uint64_t>(f.id, "/ms_to_idx", H5T_NATIVE_UINT64);
    ASSERT_EQ(x.size(), side[0] == 'l' ? s.stats.events_left : s.stats.events_right);
    ASSERT_EQ(y.size(), x.size());
    ASSERT_EQ(pol.size(), x.size());
    ASSERT_EQ(t.size(), x.size());
    for (std::size_t i = 0; i < x.size(); ++i) {
      ASSERT_LT(x[i], 640);
      ASSERT_LT(y[i], 480);
      ASSERT_LE(pol[i], 1);
      ASSERT_LE(t[i], 30'000U);
      if (i > 0) {
        ASSERT_GE(t[i], t[i - 1]) << i;
      }
    }
    // ms_to_idx[ms] = first index with t >= ms * 1000, covering the whole sequence.
    ASSERT_EQ(idx.size(), 31U);
    EXPECT_EQ(idx[0], 0U);
    for (std::size_t ms = 0; ms < idx.size(); ++ms) {
      ASSERT_LE(idx[ms], t.size());
      if (idx[ms] < t.size()) {
        ASSERT_GE(t[idx[ms]], ms * 1000U) << ms;
      }
      if (idx[ms] > 0) {
        ASSERT_LT(t[idx[ms] - 1], ms * 1000U) << ms;
      }
    }
    // rectify_map (480, 640, 2) float32 = rectify_point.
    const fs::path mp = tmp / "events" / side / "rectify_map.h5";
    H5 m{H5Fopen(mp.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
    ASSERT_GE(m.id, 0);
    const TypeInfo tr = type_of(m.id, "/rectify_map");
    EXPECT_TRUE(tr.cls == H5T_FLOAT && tr.size == 4);
    {
      H5 ds{H5Dopen2(m.id, "/rectify_map", H5P_DEFAULT), H5Dclose};
      EXPECT_EQ(dims_of(ds.id), (std::vector<hsize_t>{480, 640, 2}));
    }
    const auto map = read_all<float>(m.id, "/rectify_map", H5T_NATIVE_FLOAT);
    RigOptions ro;
    ro.kind = RigKind::Dsec;
    const RigCalibration rig = make_rig(ro);
    const CameraModel& cam = side[0] == 'l' ? rig.rig.left : rig.rig.right;
    const SO3& R = side[0] == 'l' ? rig.rig.R_rect_left : rig.rig.R_rect_right;
    for (int yy = 0; yy < 480; yy += 31) {
      for (int xx = 0; xx < 640; xx += 29) {
        const auto p = rectify_point(cam, R, rig.rig.K_rect, Vec2(xx, yy));
        ASSERT_TRUE(p.has_value());
        const std::size_t i = (static_cast<std::size_t>(yy) * 640 + static_cast<std::size_t>(xx)) * 2;
        EXPECT_NEAR(map[i], p->x(), 1e-3);
        EXPECT_NEAR(map[i + 1], p->y(), 1e-3);
      }
    }
  }
  // cam_to_cam.yaml: DSEC's keys, T_30 = T_32 T_21 T_10 rectified by R_rect0 / R_rect3, Q consistent.
  const YAML::Node cc = YAML::LoadFile((tmp / "calibration" / "cam_to_cam.yaml").string());
  for (const char* cam : {"cam0", "cam1", "cam2", "cam3", "camRect0", "camRect1", "camRect2", "camRect3"}) {
    ASSERT_TRUE(cc["intrinsics"][cam]) << cam;
    EXPECT_EQ(cc["intrinsics"][cam]["camera_matrix"].size(), 4U) << cam;
    EXPECT_EQ(cc["intrinsics"][cam]["resolution"].size(), 2U) << cam;
  }
  EXPECT_EQ(cc["intrinsics"]["cam0"]["distortion_model"].as<std::string>(), "radtan");
  const Mat4 T30 =
      yaml_mat(cc["extrinsics"]["T_32"]) * yaml_mat(cc["extrinsics"]["T_21"]) * yaml_mat(cc["extrinsics"]["T_10"]);
  const Mat3 R0 = yaml_mat(cc["extrinsics"]["R_rect0"]).topLeftCorner<3, 3>();
  const Mat3 R3 = yaml_mat(cc["extrinsics"]["R_rect3"]).topLeftCorner<3, 3>();
  EXPECT_LT((R3 * T30.topLeftCorner<3, 3>() * R0.transpose() - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-5);
  const Vec3 t_rect = R3 * T30.topRightCorner<3, 1>();
  const Mat4 Q = yaml_mat(cc["disparity_to_depth"]["cams_03"]);
  EXPECT_NEAR(1.0 / Q(3, 2), -t_rect.x(), 1e-4);
  EXPECT_NEAR(t_rect.y(), 0.0, 1e-4);
  EXPECT_NEAR(Q(2, 3), cc["intrinsics"]["camRect0"]["camera_matrix"][0].as<double>(), 1e-9);
  const Mat3 R1 = yaml_mat(cc["extrinsics"]["R_rect1"]).topLeftCorner<3, 3>();
  const Mat3 R2 = yaml_mat(cc["extrinsics"]["R_rect2"]).topLeftCorner<3, 3>();
  EXPECT_LT((R2 * yaml_mat(cc["extrinsics"]["T_21"]).topLeftCorner<3, 3>() * R1.transpose() - Mat3::Identity())
                .cwiseAbs()
                .maxCoeff(),
            1e-5);
  // groundtruth.tum on the DSEC clock.
  const io::Trajectory tum = io::read_tum(tmp / "groundtruth.tum");
  ASSERT_FALSE(tum.empty());
  EXPECT_EQ(tum.t_ns.front(), kDsecTimeOffsetUs * 1000);
}

// Every file of the output directory, by relative path.
std::map<std::string, std::string> all_files(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = read_text(e.path());
  }
  return out;
}

// On the small pinhole rig (fast), with noise and hot pixels on, in both layouts.
TEST(SimWriters, SameSeedByteIdenticalOtherSeedDiffers) {
  for (const OutputFormat format : {OutputFormat::Mvsec, OutputFormat::Dsec}) {
    const std::string preset = "unit_square";
    const double dur = 0.3;
    test::TempDir a("sim_det_a"), b("sim_det_b"), c("sim_det_c");
    (void)generate(preset, dur, 11, format, a.path(), true);
    (void)generate(preset, dur, 11, format, b.path(), true);
    (void)generate(preset, dur, 12, format, c.path(), true);
    const auto fa = all_files(a.path()), fb = all_files(b.path()), fc = all_files(c.path());
    ASSERT_GE(fa.size(), format == OutputFormat::Mvsec ? 9U : 7U);
    ASSERT_EQ(fa.size(), fb.size());
    for (const auto& [name, content] : fa) {
      ASSERT_TRUE(fb.count(name)) << name;
      EXPECT_TRUE(content == fb.at(name)) << name << " differs between two runs with one seed";
    }
    const std::string events = format == OutputFormat::Mvsec ? "seq_data.hdf5" : "events/left/events.h5";
    EXPECT_NE(fa.at(events), fc.at(events)) << "another seed must give other events";
    EXPECT_NE(fa.at("sim.json"), fc.at("sim.json"));
  }
}

}  // namespace
}  // namespace esvo::sim
