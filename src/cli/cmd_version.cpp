#include <iostream>

#include "cli/commands.hpp"
#include "esvo/common/version.hpp"

namespace esvo::cli {

Action setup_version(CLI::App& app, const GlobalOptions& /*global*/) {
  describe(app, "Print the tool version and the git describe of the build.", "esvo-cli version");
  return [] {
    std::cout << "esvo-cli " << version() << " (" << git_describe() << ")\n";
    return kExitOk;
  };
}

}  // namespace esvo::cli
