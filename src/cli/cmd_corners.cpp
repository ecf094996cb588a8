// esvo-cli corners: runs Arc* on every event of one camera and writes the corner events.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "cli/commands.hpp"
#include "esvo/common/error.hpp"
#include "esvo/common/logging.hpp"
#include "esvo/common/time.hpp"
#include "esvo/frontend/arc_star.hpp"
#include "esvo/frontend/frontend_config.hpp"
#include "esvo/io/atomic_file.hpp"
#include "esvo/io/sequence.hpp"
#include "esvo/io/text_events.hpp"

namespace esvo::cli {
namespace {

// One corner line `t x y p` (README "Output formats"): t as given, raw pixel, polarity 0/1. `line` is a
// reused buffer.
void write_corner_line(const std::string& t, unsigned x, unsigned y, bool positive, std::string* line,
                       std::ostream& out) {
  *line = t;
  *line += ' ';
  *line += std::to_string(x);
  *line += ' ';
  *line += std::to_string(y);
  *line += positive ? " 1\n" : " 0\n";
  out << *line;
}

std::optional<SensorSize> parse_sensor(const std::string& text) {
  const auto xpos = text.find_first_of("xX");
  if (xpos == std::string::npos) return std::nullopt;
  try {
    std::size_t a = 0, b = 0;
    const int w = std::stoi(text.substr(0, xpos), &a);
    const int h = std::stoi(text.substr(xpos + 1), &b);
    if (a != xpos || b != text.size() - xpos - 1 || w <= 0 || h <= 0 || w > 65536 || h > 65536) return std::nullopt;
    return SensorSize{w, h};
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

bool is_text_input(const std::filesystem::path& input) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(input, ec)) return false;
  const auto ext = input.extension().string();
  return ext != ".h5" && ext != ".hdf5";
}

// MVSEC / DSEC through the io layer: µs timestamps, printed with 6 decimals.
std::size_t corners_of_sequence(const std::string& input, CameraId camera, std::optional<SensorSize> sensor,
                                std::int64_t filter_us, io::AtomicFile& out, std::size_t* events) {
  io::InputConfig cfg;
  cfg.path = input;
  io::OpenedSequence seq = io::open_sequence(cfg);
  const SensorSize size = sensor ? *sensor : seq.source->info().sensor;
  frontend::ArcStarDetector detector(size, filter_us);
  io::ChunkCursor cursor(*seq.source, cfg.read_chunk_us, seq.window);
  StereoEventChunk chunk;
  std::size_t corners = 0;
  std::string line;
  while (cursor.next(&chunk)) {
    const EventChunk& ev = chunk.camera(camera);
    *events += ev.size();
    detector.process_range(ev, 0, ev.size(), [&](std::size_t i) {
      ++corners;
      write_corner_line(format_us_as_seconds(ev.t_us[i]), ev.x[i], ev.y[i], ev.polarity[i] > 0, &line, out.stream());
    });
  }
  return corners;
}

}  // namespace

Action setup_corners(CLI::App& app, const GlobalOptions& /*global*/) {
  describe(app,
           "Run the Arc* corner detector on every event of one camera and write each corner event "
           "`t x y p` (t in seconds as in the input, raw x y, polarity 0/1, input order).",
           "esvo-cli corners --input events.txt --sensor 240x180 --output corners.txt");
  struct Options {
    std::string input;
    std::string camera = "left";
    std::string sensor;
    std::int64_t filter_us = frontend::ArcStarConfig{}.filter_us;
    std::string output;
  };
  auto opt = std::make_shared<Options>();
  app.add_option("--input,-i", opt->input,
                 "Events: plain text `t x y p` (ECD, monocular), an MVSEC *_data.hdf5 or sequence directory, or a "
                 "DSEC sequence directory")
      ->required();
  app.add_option("--camera", opt->camera, "Camera of a stereo input: left or right (text input: left)")
      ->check(CLI::IsMember({"left", "right"}))
      ->capture_default_str();
  app.add_option("--sensor", opt->sensor, "Sensor size WxH (default: the extent of the events, with a warning)");
  app.add_option("--filter-us", opt->filter_us, "Arc* filter kappa [µs]")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--output,-o", opt->output, "Output file")->required();
  return [opt] {
    std::optional<SensorSize> sensor;
    if (!opt->sensor.empty()) {
      sensor = parse_sensor(opt->sensor);
      if (!sensor) {
        throw ConfigError("command line", {{"--sensor", "= '" + opt->sensor + "': expected WxH, e.g. 240x180"}});
      }
    }
    const std::filesystem::path input(opt->input);
    if (opt->filter_us > (std::int64_t{1} << 40)) {
      throw ConfigError("command line", {{"--filter-us", "= " + std::to_string(opt->filter_us) + ": too large"}});
    }
    if (!is_text_input(input)) {
      io::AtomicFile out(opt->output);
      std::size_t events = 0;
      const CameraId camera = opt->camera == "right" ? CameraId::Right : CameraId::Left;
      const std::size_t corners = corners_of_sequence(opt->input, camera, sensor, opt->filter_us, out, &events);
      out.commit();
      logger().info("corners: {} corners out of {} {} events written to {}", corners, events, opt->camera, opt->output);
      return kExitOk;
    }
    if (opt->camera != "left") {
      throw ConfigError("command line",
                        {{"--camera", "= '" + opt->camera + "': a plain-text input is monocular, use --camera left"}});
    }
    const io::TextEvents ev = io::read_text_events(input, sensor);
    if (!sensor) {
      sensor = ev.extent;
      logger().warn("corners: no --sensor given, using the extent of the events {}x{}", sensor->width_px,
                    sensor->height_px);
    }
    // Exact nanoseconds, so that the result matches a detector comparing the seconds as written.
    frontend::ArcStarDetector detector(*sensor, opt->filter_us * 1000);
    io::AtomicFile out(opt->output);
    std::string line;
    std::size_t corners = 0;
    for (std::size_t i = 0; i < ev.size(); ++i) {
      if (!detector.process(ev.t_ns[i], ev.x[i], ev.y[i], ev.polarity[i] > 0)) continue;
      ++corners;
      write_corner_line(ev.format_time(i), ev.x[i], ev.y[i], ev.polarity[i] > 0, &line, out.stream());
    }
    out.commit();
    logger().info("corners: {} corners out of {} events written to {}", corners, ev.size(), opt->output);
    return kExitOk;
  };
}

}  // namespace esvo::cli
