// The layering rules of docs/architecture.md, checked on the sources:
// nav/ includes only robot/ (and itself) so it cannot tell a simulator from
// hardware from a replayed log; robot/ includes nothing of the project.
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

const std::set<std::string> kLayers = {"robot", "config", "worlds", "render", "sim",
                                       "hw",    "nav",    "app",    "bench",  "tests"};

// Layer -> project layers its files may include (besides itself).
const std::map<std::string, std::set<std::string>> kAllowed = {
    {"robot", {}},
    {"config", {"robot"}},
    {"worlds", {"robot", "config"}},
    {"render", {"robot", "worlds"}},
    {"sim", {"robot", "worlds", "render"}},
    {"hw", {"robot", "config"}},
    {"nav", {"robot"}},
};

struct Violation {
  std::string file;
  int line;
  std::string include;
};

std::vector<Violation> Scan(const fs::path& root, const std::string& layer) {
  static const std::regex kInclude(R"(^\s*#\s*include\s*["<]([A-Za-z0-9_]+)/([^">]+)[">])");
  std::vector<Violation> out;
  const std::set<std::string>& allowed = kAllowed.at(layer);
  if (!fs::exists(root / layer)) return out;
  for (const auto& e : fs::recursive_directory_iterator(root / layer)) {
    const std::string ext = e.path().extension().string();
    if (!e.is_regular_file() || (ext != ".h" && ext != ".cc" && ext != ".hpp" && ext != ".cpp")) {
      continue;
    }
    std::ifstream in(e.path());
    std::string text;
    int n = 0;
    while (std::getline(in, text)) {
      ++n;
      std::smatch m;
      if (!std::regex_search(text, m, kInclude)) continue;
      const std::string target = m[1];
      if (target == layer || kLayers.count(target) == 0) continue;  // own or third-party
      if (allowed.count(target) == 0) {
        out.push_back({fs::relative(e.path(), root).string(), n, m[0]});
      }
    }
  }
  return out;
}

TEST(Layering, EveryLayerIncludesOnlyWhatItMay) {
  const fs::path root = OMNIMERGE_SOURCE_DIR;
  for (const auto& [layer, allowed] : kAllowed) {
    for (const Violation& v : Scan(root, layer)) {
      ADD_FAILURE() << v.file << ":" << v.line << ": layer '" << layer
                    << "' must not include " << v.include;
    }
  }
}

TEST(Layering, NavLinksOnlyTheRobotLayer) {
  std::ifstream in(fs::path(OMNIMERGE_SOURCE_DIR) / "nav" / "CMakeLists.txt");
  ASSERT_TRUE(in) << "nav/CMakeLists.txt missing";
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  static const std::regex kTarget(R"(omnimerge(::|_)([a-z_]+))");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), kTarget); it != std::sregex_iterator(); ++it) {
    const std::string name = (*it)[2];
    if (name == "layer" || name == "tests" || name == "path_definitions") continue;  // helpers
    EXPECT_TRUE(name == "robot" || name == "nav") << "nav/CMakeLists.txt links omnimerge::" << name;
  }
}

// The checker itself must catch a violation: run it on a planted tree.
TEST(Layering, DetectsAPlantedViolation) {
  const fs::path root = fs::temp_directory_path() / "omnimerge_layering_probe";
  fs::remove_all(root);
  fs::create_directories(root / "nav" / "slam");
  std::ofstream(root / "nav" / "slam" / "bad.cc")
      << "#include \"robot/pose2.h\"\n#include <Eigen/Dense>\n#include \"sim/world.h\"\n";
  const auto v = Scan(root, "nav");
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].line, 3);
  EXPECT_EQ(v[0].file, "nav/slam/bad.cc");
}

}  // namespace
