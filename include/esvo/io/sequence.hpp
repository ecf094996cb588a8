#pragma once
// One entry point from an InputConfig to an opened sequence: discovery, precedence, selection.
//
// Discovery in InputConfig::path (a directory, or for MVSEC also the <seq>_data.hdf5 file itself):
//   MVSEC  DIR/*_data.hdf5 (exactly one), DIR/camchain-imucam-*.yaml (exactly one), reference
//          DIR/*_gt.hdf5, optional maps DIR/*_{left,right}_{x,y}_map.txt (all four, else none)
//   DSEC   DIR/events/{left,right}/events.h5, DIR/events/{left,right}/rectify_map.h5 (optional),
//          DIR/calibration/cam_to_cam.yaml
//   either DIR/groundtruth.tum as the reference. groundtruth.tum is PREFERRED over *_gt.hdf5: it is
//          what the simulator and tools/fetch_dataset leave for a reference that is not the dataset's
//          own (DSEC), and a user who puts one next to the data means it.
// dataset = auto detects the layout (events/left/events.h5 -> DSEC; a *_data.hdf5 -> MVSEC).
// Explicit config paths (calibration, reference) override discovery; an empty reference that discovery
// does not find means "no reference". Missing or ambiguous files -> IoError naming the directory and
// the pattern.
//
// Selection (InputConfig::window): origin absolute (sequence clock, s), first_event (the events' first
// timestamp) or first_pose (the reference's first pose; needs a reference); [begin_s, begin_s +
// duration_s), duration 0 = to the end. The source serves span ∩ selection; an empty result is a
// DataError naming the sequence, the selection and the events' span.

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "esvo/geometry/stereo_rig.hpp"
#include "esvo/io/event_source.hpp"
#include "esvo/io/input_config.hpp"

namespace esvo::io {

struct SequenceFiles {
  DatasetKind kind = DatasetKind::Auto;  // Mvsec or Dsec after discovery
  std::filesystem::path dir;
  std::filesystem::path events_left;  // MVSEC: the one *_data.hdf5 (both cameras)
  std::filesystem::path events_right;
  std::filesystem::path calibration;
  std::filesystem::path reference;  // empty if none
  // Official rectification maps: MVSEC {left_x, left_y, right_x, right_y}; DSEC {left, right} in [0], [2].
  std::filesystem::path map_left_x, map_left_y, map_right_x, map_right_y;
  std::string name;  // sequence name (file stem or directory name)
  [[nodiscard]] bool has_maps() const noexcept { return !map_left_x.empty() && !map_right_x.empty(); }
};

// Discovery + precedence only (no file is opened except to list directories).
[[nodiscard]] SequenceFiles discover_sequence(const InputConfig& cfg);

struct OpenedSequence {
  DatasetKind kind = DatasetKind::Auto;
  std::unique_ptr<StereoEventSource> source;  // serves `window`
  StereoRig rig;
  // Official maps (rectification = maps); nullopt with rectification = calibration.
  std::optional<RectificationLut> left_map, right_map;
  std::filesystem::path calibration_path;
  std::filesystem::path reference_path;  // empty if none
  TimeWindow window;                     // = source->info().span
  std::string name;
  SequenceFiles files;
};

// Throws IoError / DataError (bad files), ConfigError (text input, which this entry point does not open).
[[nodiscard]] OpenedSequence open_sequence(const InputConfig& cfg);

// The selection of `window` for events spanning `events_span`; `first_pose_us` is required for
// origin first_pose (DataError otherwise). Result is not yet intersected with events_span.
[[nodiscard]] TimeWindow selection_window(const WindowConfig& window, const TimeWindow& events_span,
                                          std::optional<std::int64_t> first_pose_us, const std::string& source_name);

}  // namespace esvo::io
