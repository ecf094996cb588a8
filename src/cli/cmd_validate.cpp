#include <fmt/format.h>

#include <iostream>
#include <memory>

#include "cli/commands.hpp"
#include "esvo/config/run_config_json.hpp"

namespace esvo::cli {

Action setup_validate(CLI::App& app, const GlobalOptions& /*global*/) {
  describe(app,
           "Parse and validate a run config. Prints the resolved config (every field, defaults filled in) "
           "or every problem found, each with its JSON pointer.",
           "esvo-cli validate --config configs/mvsec_indoor_flying.json");
  struct Options {
    std::string config;
    std::vector<std::string> overrides;
    bool defaults = false;
    bool describe_fields = false;
  };
  auto opt = std::make_shared<Options>();
  app.add_option("--config,-c", opt->config, "Config file (JSON, comments allowed)")->check(CLI::ExistingFile);
  app.add_option("--set", opt->overrides, "Override a field: /json/pointer=value (repeatable)");
  app.add_flag("--defaults", opt->defaults, "Print the default config (configs/defaults.json) and exit");
  app.add_flag("--describe", opt->describe_fields, "List every field with its default, constraint and meaning");
  return [opt] {
    if (opt->defaults) {
      std::cout << config::to_json_string(config::RunConfig{});
      return kExitOk;
    }
    if (opt->describe_fields) {
      config::RunConfig c;
      config::DescribeVisitor v;
      visit_fields(v, c);
      for (const auto& row : v.rows()) {
        std::cout << fmt::format("{:<44} {:<22} {:<24} {}\n", row.pointer, row.default_value, row.constraint, row.doc);
      }
      return kExitOk;
    }
    if (opt->config.empty()) {
      std::cerr << "esvo-cli validate: --config is required (or --defaults / --describe)\n";
      return kExitUsage;
    }
    const config::RunConfig c = config::load_run_config(opt->config, opt->overrides);
    std::cout << config::to_json_string(c);
    return kExitOk;
  };
}

}  // namespace esvo::cli
