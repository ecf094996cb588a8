#include "cli/commands.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <iostream>

#include "esvo/common/error.hpp"
#include "esvo/common/version.hpp"

namespace esvo::cli {

// One setup function per subcommand (cmd_<name>.cpp).
Action setup_corners(CLI::App& app, const GlobalOptions& global);
Action setup_info(CLI::App& app, const GlobalOptions& global);
Action setup_run(CLI::App& app, const GlobalOptions& global);
Action setup_simulate(CLI::App& app, const GlobalOptions& global);
Action setup_validate(CLI::App& app, const GlobalOptions& global);
Action setup_eval(CLI::App& app, const GlobalOptions& global);
Action setup_check_thresholds(CLI::App& app, const GlobalOptions& global);
Action setup_version(CLI::App& app, const GlobalOptions& global);

const std::vector<Command>& command_table() {
  static const std::vector<Command> kCommands = {
      {"corners", "Run the Arc* corner detector on the events of one camera and write the corners", &setup_corners},
      {"info", "Describe sequences: sensor, events, span, rates, calibration, reference", &setup_info},
      {"run", "Run the stereo odometry on a sequence and evaluate it", &setup_run},
      {"simulate", "Simulate a stereo event sequence with known motion (MVSEC or DSEC layout)", &setup_simulate},
      {"validate", "Parse and validate a config; print it resolved, or every problem", &setup_validate},
      {"eval", "Evaluate a trajectory against a reference (rpg ATE/relative errors, TUM RPE)", &setup_eval},
      {"check-thresholds", "Compare metrics.json values with CI thresholds; table metric/value/threshold/pass",
       &setup_check_thresholds},
      {"version", "Print the version and git describe", &setup_version},
  };
  return kCommands;
}

void describe(CLI::App& app, const std::string& summary, const std::string& example) {
  app.description(summary + "\n\nExample:\n  " + example);
  app.footer(kExitCodeHelp);
}

namespace {

void configure_logging(const GlobalOptions& g) {
  spdlog::drop("esvo");
  auto logger = spdlog::stderr_color_mt("esvo");
  logger->set_pattern("%^[%l]%$ %v");
  auto level = spdlog::level::from_str(g.log_level);
  if (g.quiet) level = spdlog::level::err;
  logger->set_level(level);
}

}  // namespace

int run_command(int argc, const char* const* argv) {
  CLI::App app{
      "esvo-cli: feature-based event stereo visual odometry (Hadviger et al., ECMR 2021)\n"
      "Offline, deterministic batch tool for MVSEC and DSEC sequences."};
  app.footer(kExitCodeHelp);
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(version()) + " (" + std::string(git_describe()) + ")");
  GlobalOptions global;
  app.add_option("--log-level", global.log_level, "Log level: trace, debug, info, warn, error, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
  app.add_flag("--quiet,-q", global.quiet, "Only errors on stderr; no progress bar");

  std::vector<std::pair<CLI::App*, Action>> actions;
  for (const auto& cmd : command_table()) {
    CLI::App* sub = app.add_subcommand(cmd.name, cmd.summary);
    // Options given after the subcommand name are accepted too (esvo-cli run --quiet ...).
    sub->add_option("--log-level", global.log_level, "Log level: trace, debug, info, warn, error, off")
        ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
    sub->add_flag("--quiet,-q", global.quiet, "Only errors on stderr; no progress bar");
    actions.emplace_back(sub, cmd.setup(*sub, global));
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);  // prints help / version / the error
    return rc == 0 ? kExitOk : kExitUsage;
  }

  configure_logging(global);
  try {
    for (auto& [sub, action] : actions) {
      if (sub->parsed()) return action();
    }
    return kExitUsage;
  } catch (const ConfigError& e) {
    std::cerr << "esvo-cli: " << e.what() << "\n";
    return kExitUsage;
  } catch (const IoError& e) {
    std::cerr << "esvo-cli: input error: " << e.what() << "\n";
    return kExitData;
  } catch (const DataError& e) {
    std::cerr << "esvo-cli: data error: " << e.what() << "\n";
    return kExitData;
  } catch (const std::exception& e) {
    std::cerr << "esvo-cli: internal error: " << e.what() << "\n";
    return kExitInternal;
  }
}

}  // namespace esvo::cli
