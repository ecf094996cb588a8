#include "outputs.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <ctime>

#include "esvo/common/rng.hpp"
#include "esvo/common/version.hpp"
#include "esvo/common/visit.hpp"

namespace esvo::app {
namespace {

// FNV-1a of the resolved config text: identifies the configuration in metrics.json.
std::string config_hash(const std::string& text) { return fmt::format("{:016x}", fnv1a64(text)); }

std::string hostname() {
  char buf[256] = {0};
  if (::gethostname(buf, sizeof(buf) - 1) != 0) return "unknown";
  return buf;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string time_base(io::DatasetKind k) {
  switch (k) {
    case io::DatasetKind::Mvsec:
      return "MVSEC: Unix time, llround(t_s * 1e6) us";
    case io::DatasetKind::Dsec:
      return "DSEC: t + t_offset us";
    default:
      return "input clock, us";
  }
}

}  // namespace

OrderedJson estimate_json(const pipeline::EstimateRecord& r) {
  OrderedJson j;
  j["t_us"] = r.t_us;
  j["status"] = r.status;
  j["recovery"] = std::string(config::enum_name(pipeline::kRecoveryNames, r.recovery));
  j["reference"] = r.reference;
  j["left_events"] = r.left_events;
  j["corners_left"] = r.corners_left;
  j["corners_right"] = r.corners_right;
  j["stereo_matches"] = r.stereo_matches;
  j["temporal_matches"] = r.temporal_matches;
  j["circular_matches"] = r.circular_matches;
  j["ransac_hypotheses"] = r.ransac_hypotheses;
  j["inliers"] = r.inliers;
  OrderedJson samples = OrderedJson::array();
  for (const auto& s : r.samples) samples.push_back({s[0], s[1], s[2]});
  j["samples"] = std::move(samples);
  j["rmse_px"] = std::isfinite(r.rmse_px) ? OrderedJson(r.rmse_px) : OrderedJson(nullptr);
  j["gn_iterations"] = r.gn_iterations;
  return j;
}

std::vector<std::string> trajectory_header(io::DatasetKind kind) {
  return {fmt::format("esvo-cli {} ({})", version(), git_describe()),
          "pose: T_world_cam of the raw (unrectified) left event camera; world = that camera at the first estimate",
          "time: seconds on the sequence clock (" + time_base(kind) + "), printed from integer microseconds",
          "t tx ty tz qx qy qz qw"};
}

void EstimateTally::add(const pipeline::EstimateRecord& r) {
  ++estimates;
  switch (r.kind) {
    case pipeline::EstimateKind::Ok:
      ++ok;
      break;
    case pipeline::EstimateKind::Held:
      ++held;
      break;
    case pipeline::EstimateKind::Failed:
      ++failed;
      break;
  }
  corners += r.corners_left + r.corners_right;
  stereo += r.stereo_matches;
  temporal += r.temporal_matches;
  circular += r.circular_matches;
}

double realtime_factor(const TimeWindow& window, double wall_s) noexcept {
  const double span_s = static_cast<double>(window.duration_us()) * 1e-6;
  return wall_s > 0 ? span_s / wall_s : 0.0;
}

double events_per_second(std::uint64_t events, double wall_s) noexcept {
  return wall_s > 0 ? static_cast<double>(events) / wall_s : 0.0;
}

OrderedJson metrics_json(const RunMetrics& r) {
  OrderedJson m;
  m["schema_version"] = 1;
  m["tool"] = {{"version", std::string(version())}, {"git", std::string(git_describe())}};
  m["config_hash"] = config_hash(r.hashed_config);
  m["seed"] = r.seed;
  m["input"] = {{"kind", std::string(config::enum_name(io::kDatasetKindNames, r.kind))},
                {"path", r.path},
                {"name", r.name},
                {"window_us", {r.window.begin_us, r.window.end_us}},
                {"sensor", {r.width_px, r.height_px}},
                {"events_left", r.events_left},
                {"events_right", r.events_right}};
  m["counts"] = {{"estimates", r.tally.estimates},
                 {"ok", r.tally.ok},
                 {"held", r.tally.held},
                 {"failed", r.tally.failed},
                 {"corners", r.tally.corners},
                 {"stereo_matches", r.tally.stereo},
                 {"temporal_matches", r.tally.temporal},
                 {"circular_matches", r.tally.circular},
                 {"dropped_events", r.dropped_events},
                 {"frames_before_anchor", r.frames_before_anchor},
                 {"frames_without_corners", r.frames_without_corners},
                 {"late_references", r.late_references},
                 {"intervals_recovered", r.intervals_recovered},
                 {"intervals_bridged", r.intervals_bridged},
                 {"intervals_interpolated", r.intervals_interpolated},
                 {"intervals_extrapolated", r.intervals_extrapolated},
                 {"intervals_lost", r.intervals_lost},
                 {"intervals_quiet", r.intervals_quiet}};
  m["evaluation"] = r.evaluation;

  const std::uint64_t events = r.events_left + r.events_right;
  m["throughput"] = {{"events_per_s", events_per_second(events, r.wall_s)},
                     {"realtime_factor", realtime_factor(r.window, r.wall_s)}};
  const auto per_event = [&](pipeline::Stage s) {
    return events > 0 ? static_cast<double>(r.stage_ns[static_cast<std::size_t>(s)]) / static_cast<double>(events)
                      : 0.0;
  };
  m["timing"] = {{"total_s", r.wall_s},
                 {"threads", r.threads},
                 {"per_stage_ns_per_event",
                  {{"event_maps_arcstar", per_event(pipeline::Stage::EventMapsArcStar)},
                   {"matching", per_event(pipeline::Stage::Matching)},
                   {"pose", per_event(pipeline::Stage::Pose)}}}};
  m["provenance"] = {{"host", hostname()}, {"date", utc_now()}};
  return m;
}

}  // namespace esvo::app
