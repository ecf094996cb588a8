// Architecture: the algorithm modules never include HDF5, JSON, YAML, OpenCV or logging sinks, each
// module folder includes only the module folders it may (README "Layout"); the project stands alone.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <string>
#include <vector>

namespace {
namespace fs = std::filesystem;

// The module graph: which module folders (include/esvo/<module>/, src/<module>/, and every folder
// below them) may include which (a module may always include itself). Every folder must be listed.
//   algorithms: common <- geometry <- frontend, estimation <- pipeline (events in, poses out)
//   io (files), eval (metrics), sim (simulator); config assembles the module configs into RunConfig;
//   app wires a run (reader -> pipeline -> writers -> evaluation); cli is the command line.
const std::map<std::string, std::set<std::string>>& allowed_modules() {
  static const std::map<std::string, std::set<std::string>> kAllowed = {
      {"common", {}},
      {"geometry", {"common"}},
      {"frontend", {"common", "geometry"}},
      {"estimation", {"common", "geometry"}},
      {"pipeline", {"common", "geometry", "frontend", "estimation"}},
      {"io", {"common", "geometry"}},
      {"eval", {"common", "geometry", "io"}},
      // sim writes sim.json with the generic JSON visitors of io/json_visitors.hpp.
      {"sim", {"common", "geometry", "io"}},
      {"config", {"common", "frontend", "estimation", "pipeline", "io", "eval"}},
      {"app", {"common", "geometry", "frontend", "estimation", "pipeline", "io", "eval", "sim", "config"}},
      {"cli", {"common", "geometry", "frontend", "estimation", "pipeline", "io", "eval", "sim", "config", "app"}},
  };
  return kAllowed;
}

// Module folders that hold algorithms: no HDF5, JSON, YAML, OpenCV or logging sinks.
const std::set<std::string> kAlgorithmModules = {"common", "geometry", "frontend", "estimation", "pipeline"};
const std::regex kForbiddenInAlgorithms(
    R"(#include\s*[<"](hdf5\.h|H5Cpp\.h|nlohmann/|yaml-cpp/|opencv2/|spdlog/sinks/))");
const std::regex kEsvoInclude(R"(#include\s*"esvo/([a-z_]+)/)");

// The module of a file: the first folder of its path below include/esvo/ or src/.
std::string module_of(const fs::path& relative) { return relative.begin()->string(); }

TEST(Layering, ModulesIncludeOnlyWhatTheyMay) {
  const fs::path root(ESVO_SOURCE_DIR);
  std::vector<std::string> violations;
  std::size_t scanned = 0;
  for (const char* top : {"include/esvo", "src"}) {
    for (const auto& entry : fs::recursive_directory_iterator(root / top)) {
      if (!entry.is_regular_file()) continue;
      const fs::path rel = entry.path().lexically_relative(root / top);
      if (!rel.has_parent_path()) continue;  // e.g. src/CMakeLists.txt: no module
      const std::string module = module_of(rel);
      const auto it = allowed_modules().find(module);
      if (it == allowed_modules().end()) {
        violations.push_back(std::string(top) + "/" + module + ": a module folder missing from the graph");
        continue;
      }
      const std::set<std::string>& allowed = it->second;
      const bool algorithm = kAlgorithmModules.count(module) > 0;
      ++scanned;
      std::ifstream in(entry.path());
      std::string line;
      for (int line_no = 1; std::getline(in, line); ++line_no) {
        std::smatch m;
        const std::string where = std::string(top) + "/" + rel.string() + ":" + std::to_string(line_no);
        if (std::regex_search(line, m, kEsvoInclude)) {
          const std::string dep = m[1];
          if (dep != module && allowed.count(dep) == 0) violations.push_back(where + " includes esvo/" + dep);
        }
        if (algorithm && std::regex_search(line, kForbiddenInAlgorithms)) violations.push_back(where + ": " + line);
      }
    }
  }
  EXPECT_GT(scanned, 50u) << "found few files under " << root;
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
