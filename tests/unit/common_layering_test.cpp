// Architecture: the algorithm modules never include HDF5, JSON, YAML, OpenCV or logging sinks, and
// modules only include the modules below them (README "Layout"); and the project stands on its own.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <string>

namespace {
namespace fs = std::filesystem;

// Allowed esvo/<module> includes per module (a module may always include itself).
const std::map<std::string, std::set<std::string>>& allowed_modules() {
  static const std::map<std::string, std::set<std::string>> kAllowed = {
      {"common", {}},
      {"geometry", {"common"}},
      {"config", {"common", "frontend", "estimation", "pipeline", "io", "eval", "sim", "geometry"}},
      {"frontend", {"common", "geometry", "config"}},
      {"estimation", {"common", "geometry", "config"}},
      {"io", {"common", "geometry", "config"}},
      {"eval", {"common", "geometry", "config", "io"}},
      {"sim", {"common", "geometry", "config", "io"}},
      {"pipeline", {"common", "geometry", "config", "frontend", "estimation", "io", "eval"}},
  };
  return kAllowed;
}

// Third-party headers the algorithm modules must not include.
const std::set<std::string> kAlgorithmModules = {"common", "geometry", "frontend", "estimation"};
const std::regex kForbiddenInAlgorithms(R"(#include\s*[<"](hdf5\.h|H5Cpp\.h|nlohmann/|yaml-cpp/|opencv2/|spdlog/sinks/))");
const std::regex kEsvoInclude(R"(#include\s*"esvo/([a-z_]+)/)");

TEST(Layering, ModulesIncludeOnlyWhatTheyMay) {
  const fs::path root(ESVO_SOURCE_DIR);
  std::vector<std::string> violations;
  for (const char* top : {"include/esvo", "src"}) {
    for (const auto& [module, allowed] : allowed_modules()) {
      const fs::path dir = root / top / module;
      if (!fs::exists(dir)) continue;
      for (const auto& entry : fs::recursive_directory_iterator(dir)) {
        if (!entry.is_regular_file()) continue;
        std::ifstream in(entry.path());
        std::string line;
        int line_no = 0;
        while (std::getline(in, line)) {
          ++line_no;
          std::smatch m;
          const std::string where = entry.path().lexically_relative(root).string() + ":" + std::to_string(line_no);
          if (std::regex_search(line, m, kEsvoInclude)) {
            const std::string dep = m[1];
            if (dep != module && allowed.count(dep) == 0) violations.push_back(where + " includes esvo/" + dep);
          }
          // pipeline/odometry is an algorithm too; pipeline/run is the wiring layer.
          const bool algorithm = kAlgorithmModules.count(module) > 0 ||
                                 (module == "pipeline" && entry.path().filename().string().rfind("odometry", 0) == 0);
          if (algorithm && std::regex_search(line, kForbiddenInAlgorithms)) {
            violations.push_back(where + ": " + line);
          }
        }
      }
    }
  }
  for (const auto& v : violations) ADD_FAILURE() << v;
}

// The project stands alone: no file points a reader at the team's reference shelf beside the
// checkout (a clone does not have it) or at the notes kept there. The patterns are split so that this
// file does not match itself.
TEST(Repository, NoFileNamesAnythingOutsideTheCheckout) {
  const fs::path root(ESVO_SOURCE_DIR);
  const std::regex outside(std::string(R"(\.\./shar)") + "ed|\\b(method|formats|outputs|engineering)\\." + "md\\b");
  std::vector<std::string> hits;
  std::size_t scanned = 0;
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator(); ++it) {
    const fs::path rel = it->path().lexically_relative(root);
    const std::string name = it->path().filename().string();
    if (it->is_directory()) {
      // Build trees, outputs and git's own files are not the project's files.
      const bool top = !rel.has_parent_path();
      if (name == ".git" || (top && (name.rfind("build", 0) == 0 || name == "out"))) it.disable_recursion_pending();
      continue;
    }
    if (!it->is_regular_file() || it->path().extension() == ".gz") continue;
    ++scanned;
    std::ifstream in(it->path());
    std::string line;
    for (int line_no = 1; std::getline(in, line); ++line_no) {
      if (std::regex_search(line, outside)) hits.push_back(rel.string() + ":" + std::to_string(line_no) + ": " + line);
    }
  }
  EXPECT_GT(scanned, 100u) << "walked " << root << " but found few files";
  for (const auto& h : hits) ADD_FAILURE() << h;
}

}  // namespace
