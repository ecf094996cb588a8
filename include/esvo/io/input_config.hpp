#pragma once
// Where the events, calibration and reference come from, and which part of the sequence is used.
// Precedence (README "Input precedence"): CLI flags > explicit paths here > discovery in `path`.

#include <cstdint>
#include <string>
#include <vector>

#include "esvo/common/visit.hpp"

namespace esvo::io {

enum class DatasetKind { Auto, Mvsec, Dsec, Text };
inline constexpr config::EnumNames<DatasetKind, 4> kDatasetKindNames{{{"auto", DatasetKind::Auto},
                                                                      {"mvsec", DatasetKind::Mvsec},
                                                                      {"dsec", DatasetKind::Dsec},
                                                                      {"text", DatasetKind::Text}}};

enum class WindowOrigin { Absolute, FirstEvent, FirstPose };
inline constexpr config::EnumNames<WindowOrigin, 3> kWindowOriginNames{{{"absolute", WindowOrigin::Absolute},
                                                                        {"first_event", WindowOrigin::FirstEvent},
                                                                        {"first_pose", WindowOrigin::FirstPose}}};

enum class UnsortedPolicy { Error, Drop };
inline constexpr config::EnumNames<UnsortedPolicy, 2> kUnsortedPolicyNames{
    {{"error", UnsortedPolicy::Error}, {"drop", UnsortedPolicy::Drop}}};

enum class RectificationSource { Calibration, Maps };
inline constexpr config::EnumNames<RectificationSource, 2> kRectificationSourceNames{
    {{"calibration", RectificationSource::Calibration}, {"maps", RectificationSource::Maps}}};

// The part of the sequence to process: [begin_s, begin_s + duration_s) relative to `origin`.
struct WindowConfig {
  WindowOrigin origin = WindowOrigin::FirstEvent;
  double begin_s = 0.0;
  double duration_s = 0.0;  // 0: until the end of the sequence
  bool operator==(const WindowConfig&) const = default;
};

struct InputConfig {
  DatasetKind dataset = DatasetKind::Auto;
  std::string path;         // sequence directory (or file); --input overrides it
  std::string calibration;  // explicit calibration file; empty: discover in `path`
  RectificationSource rectification = RectificationSource::Calibration;
  std::string reference;      // reference trajectory (TUM or MVSEC *_gt.hdf5); empty: discover
  std::string ref_extrinsic;  // T_ref_cam: a 4x4 text file, "calib:T_10", or empty (identity)
  WindowConfig window;
  std::int64_t read_chunk_us = 50'000;  // reader chunk; never changes results
  UnsortedPolicy unsorted_policy = UnsortedPolicy::Error;
  int sensor_width_px = 0;  // text input only (no calibration file): sensor size
  int sensor_height_px = 0;
  bool operator==(const InputConfig&) const = default;
  // The sensor size is given whole or not at all.
  [[nodiscard]] std::vector<ConfigIssue> check() const {
    if ((sensor_width_px == 0) == (sensor_height_px == 0)) return {};
    return {{"/sensor_height_px", "sensor_width_px and sensor_height_px must be given together (or both 0)"}};
  }
};

template <class V>
void visit_fields(V& v, WindowConfig& c) {
  v.enumeration("origin", c.origin, kWindowOriginNames,
                "what begin_s counts from: absolute (sequence clock), first_event, first_pose");
  v.field("begin_s", c.begin_s, "start of the processed window [s]");
  v.field("duration_s", c.duration_s, "length of the processed window [s]; 0 = until the end", config::at_least(0.0));
}

template <class V>
void visit_fields(V& v, InputConfig& c) {
  v.enumeration("dataset", c.dataset, kDatasetKindNames, "input layout; auto = detect from the files");
  v.field("path", c.path, "sequence directory or file (--input overrides it)");
  v.field("calibration", c.calibration, "calibration file; empty = discover in path");
  v.enumeration("rectification", c.rectification, kRectificationSourceNames,
                "rectify from the calibration, or from the dataset's rectification maps");
  v.field("reference", c.reference, "reference trajectory (TUM or MVSEC *_gt.hdf5); empty = discover");
  v.field("ref_extrinsic", c.ref_extrinsic, "T_ref_cam: 4x4 text file, or calib:T_10 (DSEC), or empty for identity");
  v.object("window", c.window, "time window of the sequence to process");
  v.field("read_chunk_us", c.read_chunk_us, "reader chunk length [µs]; does not change results",
          config::in_range<std::int64_t>(100, 10'000'000));
  v.enumeration("unsorted_policy", c.unsorted_policy, kUnsortedPolicyNames,
                "decreasing timestamps: error, or drop and count them");
  v.field("sensor_width_px", c.sensor_width_px, "sensor width for text input; 0 = from calibration",
          config::in_range(0, 8192));
  v.field("sensor_height_px", c.sensor_height_px, "sensor height for text input; 0 = from calibration",
          config::in_range(0, 8192));
}

}  // namespace esvo::io
