#include "esvo/io/sequence.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "esvo/common/error.hpp"
#include "esvo/common/time.hpp"
#include "esvo/io/calibration.hpp"
#include "esvo/io/hdf5_events.hpp"
#include "esvo/io/reference.hpp"

namespace esvo::io {
namespace fs = std::filesystem;

namespace {

bool is_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

// Regular files in `dir` whose name starts with `prefix` and ends with `suffix`, sorted.
std::vector<fs::path> glob(const fs::path& dir, const std::string& prefix, const std::string& suffix) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file(ec)) continue;
    const std::string name = entry.path().filename().string();
    if (name.size() >= prefix.size() + suffix.size() && name.starts_with(prefix) && name.ends_with(suffix)) {
      out.push_back(entry.path());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string join_names(const std::vector<fs::path>& files) {
  std::string s;
  for (const auto& f : files) s += (s.empty() ? "" : ", ") + f.filename().string();
  return s;
}

// Exactly one match, or an IoError naming the directory and the pattern.
fs::path one(const fs::path& dir, const std::string& prefix, const std::string& suffix, bool required) {
  const auto files = glob(dir, prefix, suffix);
  if (files.size() > 1) {
    throw IoError(fmt::format("{}: ambiguous: several files match {}*{} ({}); name the one to use in the config",
                              dir.string(), prefix, suffix, join_names(files)));
  }
  if (files.empty()) {
    if (required) throw IoError(fmt::format("{}: no file matches {}*{}", dir.string(), prefix, suffix));
    return {};
  }
  return files.front();
}

DatasetKind detect(const fs::path& dir) {
  if (is_file(dir / "events/left/events.h5")) return DatasetKind::Dsec;
  if (!glob(dir, "", "_data.hdf5").empty()) return DatasetKind::Mvsec;
  throw IoError(
      fmt::format("{}: cannot detect the dataset layout: neither a DSEC events/left/events.h5 nor an MVSEC "
                  "*_data.hdf5 is there",
                  dir.string()));
}

}  // namespace

SequenceFiles discover_sequence(const InputConfig& cfg) {
  if (cfg.dataset == DatasetKind::Text) {
    throw ConfigError("input",
                      {{"/input/dataset", "text input is opened by the text-events reader, not open_sequence"}});
  }
  if (cfg.path.empty()) throw ConfigError("input", {{"/input/path", "no input given (--input or /input/path)"}});
  SequenceFiles f;
  fs::path path(cfg.path);
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(fmt::format("{}: input not found", path.string()));
  fs::path data_file;
  if (fs::is_regular_file(path, ec)) {
    // A single MVSEC data file.
    if (cfg.dataset == DatasetKind::Dsec) {
      throw IoError(
          fmt::format("{}: DSEC input must be the sequence directory (with events/ and calibration/)", path.string()));
    }
    data_file = path;
    f.dir = path.parent_path().empty() ? fs::path(".") : path.parent_path();
    f.kind = DatasetKind::Mvsec;
  } else {
    f.dir = path;
    f.kind = cfg.dataset == DatasetKind::Auto ? detect(path) : cfg.dataset;
  }

  if (f.kind == DatasetKind::Mvsec) {
    if (data_file.empty()) data_file = one(f.dir, "", "_data.hdf5", true);
    f.events_left = f.events_right = data_file;
    const std::string stem = data_file.filename().string();
    f.name = stem.ends_with("_data.hdf5") ? stem.substr(0, stem.size() - 10) : data_file.stem().string();
    f.calibration = cfg.calibration.empty() ? one(f.dir, "camchain-imucam-", ".yaml", true) : fs::path(cfg.calibration);
    // Maps: prefer the ones named after the sequence, else after the scene (indoor_flying_left_x_map.txt).
    const auto maps = glob(f.dir, "", "_left_x_map.txt");
    if (maps.size() > 1) {
      throw IoError(
          fmt::format("{}: ambiguous: several files match *_left_x_map.txt ({})", f.dir.string(), join_names(maps)));
    }
    if (maps.size() == 1) {
      const std::string n = maps[0].filename().string();
      const std::string base = n.substr(0, n.size() - std::string("_left_x_map.txt").size());
      f.map_left_x = f.dir / (base + "_left_x_map.txt");
      f.map_left_y = f.dir / (base + "_left_y_map.txt");
      f.map_right_x = f.dir / (base + "_right_x_map.txt");
      f.map_right_y = f.dir / (base + "_right_y_map.txt");
      for (const auto& m : {f.map_left_y, f.map_right_x, f.map_right_y}) {
        if (!is_file(m)) {
          throw IoError(fmt::format("{}: found {} but not {} (the four *_{{left,right}}_{{x,y}}_map.txt go together)",
                                    f.dir.string(), f.map_left_x.filename().string(), m.filename().string()));
        }
      }
    }
    if (!cfg.reference.empty()) {
      f.reference = cfg.reference;
    } else if (is_file(f.dir / "groundtruth.tum")) {
      f.reference = f.dir / "groundtruth.tum";
    } else {
      f.reference = one(f.dir, "", "_gt.hdf5", false);
    }
  } else if (f.kind == DatasetKind::Dsec) {
    f.events_left = f.dir / "events/left/events.h5";
    f.events_right = f.dir / "events/right/events.h5";
    for (const auto& e : {f.events_left, f.events_right}) {
      if (!is_file(e))
        throw IoError(fmt::format("{}: missing {} (DSEC layout)", f.dir.string(), fs::relative(e, f.dir).string()));
    }
    f.calibration = cfg.calibration.empty() ? f.dir / "calibration/cam_to_cam.yaml" : fs::path(cfg.calibration);
    if (!is_file(f.calibration)) throw IoError(fmt::format("{}: calibration file not found", f.calibration.string()));
    if (is_file(f.dir / "events/left/rectify_map.h5") && is_file(f.dir / "events/right/rectify_map.h5")) {
      f.map_left_x = f.map_left_y = f.dir / "events/left/rectify_map.h5";
      f.map_right_x = f.map_right_y = f.dir / "events/right/rectify_map.h5";
    }
    if (!cfg.reference.empty()) {
      f.reference = cfg.reference;
    } else if (is_file(f.dir / "groundtruth.tum")) {
      f.reference = f.dir / "groundtruth.tum";
    }
    f.name = fs::absolute(f.dir).lexically_normal().filename().string();
    if (f.name.empty()) f.name = fs::absolute(f.dir).lexically_normal().parent_path().filename().string();
  } else {
    throw ConfigError("input", {{"/input/dataset", "unsupported dataset kind"}});
  }
  if (!is_file(f.calibration)) throw IoError(fmt::format("{}: calibration file not found", f.calibration.string()));
  if (!f.reference.empty() && !is_file(f.reference)) {
    throw IoError(fmt::format("{}: reference file not found", f.reference.string()));
  }
  return f;
}

TimeWindow selection_window(const WindowConfig& w, const TimeWindow& events_span,
                            std::optional<std::int64_t> first_pose_us, const std::string& source_name) {
  std::int64_t origin = 0;
  switch (w.origin) {
    case WindowOrigin::Absolute:
      origin = 0;
      break;
    case WindowOrigin::FirstEvent:
      origin = events_span.begin_us;
      break;
    case WindowOrigin::FirstPose:
      if (!first_pose_us) {
        throw DataError(
            fmt::format("{}: window origin first_pose needs a reference trajectory, but none was given "
                        "or found",
                        source_name));
      }
      origin = *first_pose_us;
      break;
  }
  const std::int64_t begin = origin + seconds_to_us(w.begin_s);
  const std::int64_t end =
      w.duration_s > 0.0 ? begin + seconds_to_us(w.duration_s) : std::max(begin, events_span.end_us);
  return {begin, end};
}

OpenedSequence open_sequence(const InputConfig& cfg) {
  OpenedSequence s;
  s.files = discover_sequence(cfg);
  const SequenceFiles& f = s.files;
  s.kind = f.kind;
  s.name = f.name;
  s.calibration_path = f.calibration;
  s.reference_path = f.reference;

  std::optional<ForwardMap> map_l, map_r;
  if (f.kind == DatasetKind::Mvsec) {
    s.rig = load_stereo_calibration(f.calibration);
    if (cfg.rectification == RectificationSource::Maps) {
      if (!f.has_maps()) {
        throw IoError(fmt::format("{}: rectification = maps, but no *_{{left,right}}_{{x,y}}_map.txt were found",
                                  f.dir.string()));
      }
      map_l = load_mvsec_map(f.map_left_x, f.map_left_y, s.rig.left.size());
      map_r = load_mvsec_map(f.map_right_x, f.map_right_y, s.rig.right.size());
    }
  } else {
    s.rig = load_stereo_calibration(f.calibration);
    if (cfg.rectification == RectificationSource::Maps) {
      if (!f.has_maps()) {
        throw IoError(fmt::format("{}: rectification = maps, but events/{{left,right}}/rectify_map.h5 were not found",
                                  f.dir.string()));
      }
      map_l = load_dsec_rectify_map(f.map_left_x, s.rig.left.size());
      map_r = load_dsec_rectify_map(f.map_right_x, s.rig.right.size());
    }
  }
  if (map_l) s.left_map = make_lut(s.rig, CameraId::Left, std::move(*map_l));
  if (map_r) s.right_map = make_lut(s.rig, CameraId::Right, std::move(*map_r));
  if (s.rig.left.size() != s.rig.right.size()) {
    throw IoError(fmt::format("{}: the left and right cameras have different resolutions", f.calibration.string()));
  }

  auto open = [&](std::optional<TimeWindow> selection) -> std::unique_ptr<StereoEventSource> {
    if (f.kind == DatasetKind::Mvsec) {
      MvsecEventsOptions o;
      o.file = f.events_left;
      o.sensor = s.rig.left.size();
      o.unsorted_policy = cfg.unsorted_policy;
      o.selection = selection;
      o.description = "mvsec:" + f.events_left.string();
      return open_mvsec_events(o);
    }
    DsecEventsOptions o;
    o.left_file = f.events_left;
    o.right_file = f.events_right;
    o.sensor = s.rig.left.size();
    o.unsorted_policy = cfg.unsorted_policy;
    o.selection = selection;
    o.description = "dsec:" + f.dir.string();
    return open_dsec_events(o);
  };

  auto full = open(std::nullopt);
  const TimeWindow events_span = full->info().span;
  const std::string where = full->info().description;
  if (events_span.empty()) throw DataError(fmt::format("{}: the sequence has no events", where));
  std::optional<std::int64_t> first_pose_us;
  if (cfg.window.origin == WindowOrigin::FirstPose && !f.reference.empty()) {
    const Trajectory ref = load_reference(f.reference);
    // First pose in µs, rounded up so that the window never starts before the pose.
    const std::int64_t ns = ref.t_ns.front();
    first_pose_us = ns >= 0 ? (ns + 999) / 1000 : -((-ns) / 1000);
  }
  const TimeWindow sel = selection_window(cfg.window, events_span, first_pose_us, where);
  const bool whole = sel.begin_us <= events_span.begin_us && sel.end_us >= events_span.end_us;
  s.source = whole ? std::move(full) : open(sel);
  s.window = s.source->info().span;
  if (s.window.empty()) {
    throw DataError(fmt::format("{}: the selected window [{}, {}) s is empty or outside the events' span [{}, {}) s",
                                where, format_us_as_seconds(sel.begin_us), format_us_as_seconds(sel.end_us),
                                format_us_as_seconds(events_span.begin_us), format_us_as_seconds(events_span.end_us)));
  }
  return s;
}

}  // namespace esvo::io
