#include <fmt/format.h>

#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include "cli/commands.hpp"
#include "cli/progress_bar.hpp"
#include "esvo/common/error.hpp"
#include "esvo/io/atomic_file.hpp"
#include "esvo/io/json_visitors.hpp"
#include "esvo/sim/generate.hpp"
#include "esvo/sim/presets.hpp"

namespace esvo::cli {
namespace fs = std::filesystem;

Action setup_simulate(CLI::App& app, const GlobalOptions& global) {
  std::string presets;
  for (const auto& n : sim::preset_names()) presets += (presets.empty() ? "" : ", ") + n;
  describe(app,
           "Simulate a stereo event-camera sequence with known motion and write it in the MVSEC or DSEC layout, "
           "with groundtruth.tum (raw left camera T_world_cam) and sim.json. Presets: " +
               presets + ".",
           "esvo-cli simulate --preset mvsec_indoor_flying --duration 20 --seed 1 --format mvsec --output data/sim_if");
  struct Options {
    std::string preset;
    double duration_s = 10.0;
    std::uint64_t seed = 0;
    std::string format;
    std::string output;
    std::string name;
    std::string options_file;
    bool force = false;
  };
  auto opt = std::make_shared<Options>();
  app.add_option("--preset,-p", opt->preset, "Preset: " + presets)->required();
  app.add_option("--duration", opt->duration_s, "Simulated duration [s]")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 3600.0));
  app.add_option("--seed", opt->seed, "Random seed (scene, trajectory, thresholds, noise)")->capture_default_str();
  app.add_option("--format", opt->format, "Output layout: mvsec or dsec (default: the preset's)")
      ->check(CLI::IsMember({"mvsec", "dsec"}));
  app.add_option("--output,-o", opt->output, "Output directory (must be empty unless --force)")->required();
  app.add_option("--name", opt->name, "MVSEC file prefix <name>_data.hdf5 ... (default: the preset's name)");
  app.add_option("--options", opt->options_file,
                 "JSON file with simulator options overriding the preset (same keys as sim.json's \"options\")")
      ->check(CLI::ExistingFile);
  app.add_flag("--force", opt->force, "Write into a non-empty output directory");
  const GlobalOptions* g = &global;
  return [opt, g] {
    sim::GenerateRequest req;
    req.preset = opt->preset;
    req.options = sim::preset_options(opt->preset, opt->duration_s, opt->seed);
    if (!opt->options_file.empty()) {
      const std::string text = io::read_file(opt->options_file);
      config::Json j;
      try {
        j = config::Json::parse(text, nullptr, true, true);
      } catch (const config::Json::parse_error& e) {
        throw ConfigError(opt->options_file, {{"", std::string("invalid JSON: ") + e.what()}});
      }
      // Overlay: start from the preset's options, then apply the file's keys.
      config::OrderedJson base = config::struct_to_json(req.options);
      config::Json merged = config::Json::parse(base.dump());
      merged.merge_patch(j);
      req.options = config::parse_struct<sim::SimOptions>(merged, opt->options_file);
      if (j.contains("duration_s") == false) req.options.duration_s = opt->duration_s;
    }
    req.seed = opt->seed;
    req.format = opt->format.empty() ? sim::preset_format(opt->preset) : sim::parse_format(opt->format);
    req.name = opt->name.empty() ? opt->preset : opt->name;
    const fs::path dir(opt->output);
    std::error_code ec;
    if (fs::exists(dir, ec)) {
      if (!fs::is_directory(dir, ec)) {
        throw ConfigError("--output", {{"--output", fmt::format("{} exists and is not a directory", dir.string())}});
      }
      if (!opt->force && !fs::is_empty(dir, ec)) {
        throw ConfigError("--output",
                          {{"--output", fmt::format("{} is not empty (use --force to overwrite)", dir.string())}});
      }
    }
    fs::create_directories(dir, ec);
    if (ec) throw IoError(fmt::format("{}: cannot create output directory ({})", dir.string(), ec.message()));
    req.output_dir = dir;
    ProgressBar bar("simulate", "ev", g->quiet);
    const sim::GenerateSummary s = sim::generate_sequence(req, &bar);
    bar.finish();
    const double dur = req.options.duration_s;
    if (!g->quiet) {
      std::cout << fmt::format(
          "simulated {} s of {} ({} layout, seed {}): {} left / {} right events ({:.0f} / {:.0f} ev/s), {} render "
          "steps, "
          "GT path {:.3f} m, {} hover interval(s) -> {}\n",
          dur, req.preset, sim::format_name(req.format), req.seed, s.stats.events_left, s.stats.events_right,
          static_cast<double>(s.stats.events_left) / dur, static_cast<double>(s.stats.events_right) / dur,
          s.stats.render_steps, s.path_length_m, s.hover_intervals_us.size(), dir.string());
    }
    return kExitOk;
  };
}

}  // namespace esvo::cli
