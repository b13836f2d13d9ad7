#include "config/yaml_loader.h"

#include <fstream>
#include <sstream>

namespace omnimerge::config {

std::string Where(const YAML::Node& node, const std::string& source) {
  const YAML::Mark m = node.Mark();
  if (m.is_null()) return source;
  return source + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
}

Result<YAML::Node> ParseYaml(const std::string& text, const std::string& source) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return InvalidArgument(source + ":" + std::to_string(e.mark.line + 1) + ":" +
                           std::to_string(e.mark.column + 1) + ": malformed YAML: " + e.msg);
  }
}

Result<YAML::Node> ParseYamlFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) return NotFound("cannot open '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseYaml(ss.str(), path);
}

namespace internal {

void FieldReader::Finish() {
  for (const auto& kv : node_) {
    const std::string key = kv.first.Scalar();
    if (known_.count(key) == 0) {
      std::string known;
      for (const std::string& k : known_) known += (known.empty() ? "" : ", ") + k;
      errors_->push_back(Where(kv.first, source_) + ": unknown key '" + prefix_ + key +
                         "' (known keys: " + known + ")");
    }
  }
}

bool FieldReader::Scalar(const YAML::Node& n, const std::string& name, const char* expected) {
  if (n.IsScalar()) return true;
  Fail(n, name, std::string("expected ") + expected + ", got a " +
                    (n.IsSequence() ? "list" : n.IsMap() ? "mapping" : "null"));
  return false;
}

bool FieldReader::ReadDoubles(const YAML::Node& n, const std::string& name, size_t count,
                              double* out) {
  if (!n.IsSequence() || n.size() != count) {
    Fail(n, name, "expected a list of " + std::to_string(count) + " numbers");
    return false;
  }
  const size_t before = errors_->size();
  for (size_t i = 0; i < count; ++i) Read(n[i], name + "[" + std::to_string(i) + "]", &out[i]);
  return errors_->size() == before;
}

Status Collect(const std::vector<std::string>& errors) {
  if (errors.empty()) return Status::Ok();
  std::string msg = errors.front();
  if (errors.size() > 1) msg += " (and " + std::to_string(errors.size() - 1) + " more)";
  return InvalidArgument(msg);
}

}  // namespace internal
}  // namespace omnimerge::config
