#include "worlds/world_loader.h"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "config/yaml_loader.h"
#include "worlds/generator.h"
#include "worlds/mesh_import.h"
#include "worlds/world_mesh.h"

namespace omnimerge::worlds {
namespace fs = std::filesystem;

namespace {

// The node an issue path ("walls[3].points") names, or the deepest one that exists.
// (yaml-cpp: `a = b` on nodes assigns contents; reset() rebinds.)
YAML::Node NodeAt(const YAML::Node& root, const std::string& path) {
  YAML::Node node;
  node.reset(root);
  std::stringstream ss(path);
  std::string token;
  while (std::getline(ss, token, '.')) {
    if (token.empty()) continue;
    std::string key = token;
    int index = -1;
    const size_t br = token.find('[');
    if (br != std::string::npos) {
      key = token.substr(0, br);
      index = std::atoi(token.c_str() + br + 1);
    }
    if (!node.IsMap() || !node[key]) return node;
    YAML::Node next;
    next.reset(node[key]);
    if (index >= 0) {
      if (!next.IsSequence() || index >= static_cast<int>(next.size())) return next;
      YAML::Node item;
      item.reset(next[index]);
      next.reset(item);
    }
    node.reset(next);
  }
  return node;
}

std::string ResolvePath(const std::string& source, const std::string& rel) {
  const fs::path p(rel);
  if (p.is_absolute() || source.empty()) return p.string();
  return (fs::path(source).parent_path() / p).lexically_normal().string();
}

// Loads meshes and checks texture images; errors at the key's line.
void LoadAssets(const YAML::Node& root, const std::string& source, World* world,
                std::vector<std::string>* errors) {
  for (size_t i = 0; i < world->furniture.size(); ++i) {
    Furniture& f = world->furniture[i];
    if (f.shape != "mesh") continue;
    const std::string where =
        config::Where(NodeAt(root, "furniture[" + std::to_string(i) + "].mesh"), source);
    Result<TriangleMesh> m = LoadMeshFile(ResolvePath(source, f.mesh), f.scale);
    if (!m.ok()) {
      errors->push_back(where + ": furniture" + (f.name.empty() ? "" : " '" + f.name + "'") + ": " +
                        m.status().message());
      continue;
    }
    f.mesh_data = std::make_shared<const TriangleMesh>(std::move(m).value());
  }
  for (size_t i = 0; i < world->materials.size(); ++i) {
    const Material& m = world->materials[i];
    if (m.pattern != "image") continue;
    const std::string path = ResolvePath(source, m.image);
    const std::string where =
        config::Where(NodeAt(root, "materials[" + std::to_string(i) + "].image"), source);
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) {
      errors->push_back(where + ": material '" + m.name + "': image '" + path + "' does not exist");
    } else if (cv::imread(path, cv::IMREAD_COLOR).empty()) {
      errors->push_back(where + ": material '" + m.name + "': image '" + path + "' is unreadable");
    }
  }
}

Result<World> ParseWorldNode(const YAML::Node& root, const std::string& source,
                             std::vector<std::string>* all) {
  auto fail = [&](std::vector<std::string> errors) -> Status {
    if (all) all->insert(all->end(), errors.begin(), errors.end());
    std::string msg = errors.front();
    if (errors.size() > 1) msg += " (and " + std::to_string(errors.size() - 1) + " more)";
    return InvalidArgument(msg);
  };
  if (!root.IsMap()) return fail({config::Where(root, source) + ": a world file is a mapping of keys"});
  const YAML::Node v = root["version"];
  if (!v) {
    return fail({config::Where(root, source) + ": missing 'version: " +
                 std::to_string(kWorldFormatVersion) + "' (world format version)"});
  }
  int version = -1;
  if (!v.IsScalar() || !YAML::convert<int>::decode(v, version) || version != kWorldFormatVersion) {
    return fail({config::Where(v, source) + ": world format version '" +
                 (v.IsScalar() ? v.Scalar() : std::string("?")) +
                 "' is not supported (this build reads version " + std::to_string(kWorldFormatVersion) +
                 ")"});
  }
  World world;
  {
    // The one YAML loader's field reader, keeping every error (not only the first).
    std::vector<std::string> errors;
    config::internal::FieldReader top(root, source, "", &errors);
    world.Fields(top);
    top.Finish();
    if (errors.empty()) {
      const Status s = world.Validate();
      if (!s.ok()) errors.push_back(config::Where(root, source) + ": " + s.message());
    }
    if (!errors.empty()) return fail(errors);
  }
  world.source_path = source;
  EnsureDefaultMaterial(&world);
  std::vector<std::string> errors;
  LoadAssets(root, source, &world, &errors);
  const size_t asset_errors = errors.size();
  for (const WorldIssue& issue : CheckWorld(world)) {
    // A mesh that failed to load was reported above, with the reason.
    if (asset_errors > 0 && issue.path.size() > 5 &&
        issue.path.compare(issue.path.size() - 5, 5, ".mesh") == 0) {
      continue;
    }
    errors.push_back(config::Where(NodeAt(root, issue.path), source) + ": " + issue.message);
  }
  if (!errors.empty()) return fail(errors);
  return world;
}

bool LooksLikePath(const std::string& s) {
  auto ends = [&](const char* suf) {
    const std::string x(suf);
    return s.size() >= x.size() && s.compare(s.size() - x.size(), x.size(), x) == 0;
  };
  return s.find('/') != std::string::npos || ends(".yaml") || ends(".yml");
}

// --- writer -------------------------------------------------------------

std::string Num(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

template <typename T>
struct IsVec : std::false_type {};
template <typename T, typename A>
struct IsVec<std::vector<T, A>> : std::true_type {};

class FieldWriter {
 public:
  FieldWriter(YAML::Emitter& e, bool flow) : e_(e), flow_(flow) {}
  template <typename F>
  void operator()(const char* key, F& field, const char*) {
    if constexpr (std::is_same_v<F, std::string>) {
      if (field.empty()) return;
    }
    if constexpr (IsVec<F>::value) {
      if (field.empty()) return;
    }
    e_ << YAML::Key << key << YAML::Value;
    Write(field);
  }
  template <typename F>
  void Write(F& f) {
    if constexpr (std::is_same_v<F, bool>) {
      e_ << (f ? "true" : "false");
    } else if constexpr (std::is_integral_v<F>) {
      e_ << std::to_string(f);
    } else if constexpr (std::is_floating_point_v<F>) {
      e_ << Num(f);
    } else if constexpr (std::is_same_v<F, std::string>) {
      e_ << YAML::DoubleQuoted << f;
    } else if constexpr (std::is_same_v<F, Pose2>) {
      e_ << YAML::Flow << YAML::BeginSeq << Num(f.x) << Num(f.y) << Num(f.theta) << YAML::EndSeq;
    } else if constexpr (std::is_same_v<F, Point2>) {
      e_ << YAML::Flow << YAML::BeginSeq << Num(f.x) << Num(f.y) << YAML::EndSeq;
    } else if constexpr (IsVec<F>::value) {
      using T = typename F::value_type;
      const bool inner_flow = flow_ || !HasFields<T>;
      if (inner_flow) e_ << YAML::Flow;
      e_ << YAML::BeginSeq;
      for (auto& x : f) {
        if constexpr (HasFields<T>) {
          FieldWriter w(e_, true);
          e_ << YAML::Flow << YAML::BeginMap;
          x.Fields(w);
          e_ << YAML::EndMap;
        } else {
          Write(x);
        }
      }
      e_ << YAML::EndSeq;
    } else {
      static_assert(sizeof(F) == 0, "unsupported field type");
    }
  }

 private:
  YAML::Emitter& e_;
  bool flow_;
};

}  // namespace

Result<World> ParseWorld(const std::string& yaml_text, const std::string& source,
                         std::vector<std::string>* defects) {
  Result<YAML::Node> root = config::ParseYaml(yaml_text, source);
  if (!root.ok()) {
    if (defects) defects->push_back(root.status().message());
    return root.status();
  }
  return ParseWorldNode(*root, source, defects);
}

Result<World> LoadWorldFile(const std::string& path, std::vector<std::string>* defects) {
  Result<YAML::Node> root = config::ParseYamlFile(path);
  if (!root.ok()) {
    if (defects) defects->push_back(root.status().message());
    return root.status();
  }
  return ParseWorldNode(*root, path, defects);
}

std::string BuiltinWorldDir() {
  if (const char* env = std::getenv("OMNIMERGE_WORLDS_DIR"); env && *env) return env;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    for (const fs::path& c : {exe.parent_path() / "../share/omnimerge/worlds",
                              exe.parent_path() / "worlds"}) {
      if (fs::is_regular_file(c / "floor.yaml", ec)) return c.lexically_normal().string();
    }
  }
#ifdef OMNIMERGE_SOURCE_DIR
  return std::string(OMNIMERGE_SOURCE_DIR) + "/worlds/data";
#else
  return "worlds/data";
#endif
}

std::vector<std::string> BuiltinWorldNames() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(BuiltinWorldDir(), ec)) {
    if (e.path().extension() == ".yaml") names.push_back(e.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

Result<World> LoadWorld(const std::string& name_or_path, std::vector<std::string>* defects) {
  std::error_code ec;
  if (name_or_path.starts_with(kGeneratedPrefix)) {
    const std::string digits = name_or_path.substr(kGeneratedPrefix.size());
    uint64_t seed = 0;
    const auto [end, err] = std::from_chars(digits.data(), digits.data() + digits.size(), seed);
    if (digits.empty() || err != std::errc() || end != digits.data() + digits.size()) {
      const Status s = InvalidArgument("world '" + name_or_path + "': expected generated:<seed>, a non-negative integer");
      if (defects) defects->push_back(s.message());
      return s;
    }
    return GenerateFloor(GeneratorOptions{}, seed);
  }
  if (LooksLikePath(name_or_path) || fs::is_regular_file(name_or_path, ec)) {
    return LoadWorldFile(name_or_path, defects);
  }
  const std::string path = BuiltinWorldDir() + "/" + name_or_path + ".yaml";
  if (!fs::is_regular_file(path, ec)) {
    std::string known;
    for (const std::string& n : BuiltinWorldNames()) known += (known.empty() ? "" : ", ") + n;
    const Status s = NotFound("unknown world '" + name_or_path + "' (built-in: " + known +
                              "; or give a path to a .yaml file)");
    if (defects) defects->push_back(s.message());
    return s;
  }
  return LoadWorldFile(path, defects);
}

std::string WorldToYaml(const World& world_in) {
  World world = world_in;
  world.version = kWorldFormatVersion;
  YAML::Emitter e;
  e << YAML::BeginMap;
  FieldWriter w(e, false);
  world.Fields(w);
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

uint64_t WorldHash(const World& world) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : WorldToYaml(world)) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace omnimerge::worlds
