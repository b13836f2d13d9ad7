// The one YAML loader: reads any options struct that lists its Fields()
// (robot/options.h) and rejects, with file:line:col,
//   - malformed YAML,
//   - unknown keys (a typo must not silently fall back to a default),
//   - wrong types and non-finite numbers,
//   - and any nested struct whose Validate() fails (at that struct's line).
// Keys that are absent keep the struct's defaults.
//
// Supported field types: bool, integers, float/double, std::string, Pose2
// ([x, y, theta]), Point2 ([x, y]), std::vector of any supported type, and
// nested structs with Fields().
#pragma once

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "robot/options.h"
#include "robot/pose2.h"
#include "robot/status.h"

namespace omnimerge::config {

// "source:line:col" of a node (1-based), or "source" when the node has no mark.
std::string Where(const YAML::Node& node, const std::string& source);

// Parses YAML text; a syntax error comes back as "source:line:col: ...".
Result<YAML::Node> ParseYaml(const std::string& text, const std::string& source);
Result<YAML::Node> ParseYamlFile(const std::string& path);

namespace internal {

template <typename T>
struct IsVector : std::false_type {};
template <typename T, typename A>
struct IsVector<std::vector<T, A>> : std::true_type {};

class FieldReader {
 public:
  FieldReader(const YAML::Node& node, std::string source, std::string prefix,
              std::vector<std::string>* errors)
      : node_(node), source_(std::move(source)), prefix_(std::move(prefix)), errors_(errors) {}

  template <typename F>
  void operator()(const char* key, F& field, const char* /*unit*/) {
    known_.insert(key);
    const YAML::Node child = node_[key];
    if (child) Read(child, prefix_ + key, &field);
  }

  // Reports keys that no Fields() entry claimed.
  void Finish();

  template <typename F>
  void Read(const YAML::Node& n, const std::string& name, F* out);

 private:
  void Fail(const YAML::Node& n, const std::string& name, const std::string& what) {
    errors_->push_back(Where(n, source_) + ": " + name + ": " + what);
  }
  bool Scalar(const YAML::Node& n, const std::string& name, const char* expected);
  bool ReadDoubles(const YAML::Node& n, const std::string& name, size_t count, double* out);

  YAML::Node node_;
  std::string source_;
  std::string prefix_;
  std::vector<std::string>* errors_;
  std::set<std::string> known_;
};

template <typename F>
void FieldReader::Read(const YAML::Node& n, const std::string& name, F* out) {
  if constexpr (std::is_same_v<F, bool>) {
    if (!Scalar(n, name, "true or false")) return;
    if (!YAML::convert<bool>::decode(n, *out)) Fail(n, name, "expected true or false, got '" + n.Scalar() + "'");
  } else if constexpr (std::is_integral_v<F>) {
    if (!Scalar(n, name, "an integer")) return;
    if (!YAML::convert<F>::decode(n, *out)) Fail(n, name, "expected an integer, got '" + n.Scalar() + "'");
  } else if constexpr (std::is_floating_point_v<F>) {
    if (!Scalar(n, name, "a number")) return;
    F v{};
    if (!YAML::convert<F>::decode(n, v)) {
      Fail(n, name, "expected a number, got '" + n.Scalar() + "'");
    } else if (!std::isfinite(v)) {
      Fail(n, name, "expected a finite number, got '" + n.Scalar() + "'");
    } else {
      *out = v;
    }
  } else if constexpr (std::is_same_v<F, std::string>) {
    if (Scalar(n, name, "a string")) *out = n.Scalar();
  } else if constexpr (std::is_same_v<F, Pose2>) {
    double v[3];
    if (ReadDoubles(n, name, 3, v)) *out = {v[0], v[1], v[2]};
  } else if constexpr (std::is_same_v<F, Point2>) {
    double v[2];
    if (ReadDoubles(n, name, 2, v)) *out = {v[0], v[1]};
  } else if constexpr (IsVector<F>::value) {
    if (!n.IsSequence()) {
      Fail(n, name, "expected a list");
      return;
    }
    out->clear();
    for (size_t i = 0; i < n.size(); ++i) {
      typename F::value_type item{};
      Read(n[i], name + "[" + std::to_string(i) + "]", &item);
      out->push_back(std::move(item));
    }
  } else if constexpr (HasFields<F>) {
    if (!n.IsMap()) {
      Fail(n, name, "expected a mapping of keys");
      return;
    }
    const size_t before = errors_->size();
    FieldReader nested(n, source_, name + ".", errors_);
    out->Fields(nested);
    nested.Finish();
    if constexpr (Options<F>) {
      if (errors_->size() == before) {
        const Status s = out->Validate();
        if (!s.ok()) Fail(n, name, s.message());
      }
    }
  } else {
    static_assert(sizeof(F) == 0, "field type not supported by the YAML loader");
  }
}

Status Collect(const std::vector<std::string>& errors);

}  // namespace internal

// Reads the keys of `node` into `*out` (which holds the defaults).
template <HasFields T>
Status ReadNode(const YAML::Node& node, const std::string& source, T* out) {
  if (node && !node.IsNull()) {
    if (!node.IsMap()) return InvalidArgument(Where(node, source) + ": expected a mapping of keys");
    std::vector<std::string> errors;
    internal::FieldReader top(node, source, "", &errors);
    out->Fields(top);
    top.Finish();
    OM_RETURN_IF_ERROR(internal::Collect(errors));
  }
  if constexpr (Options<T>) {
    const Status s = out->Validate();
    if (!s.ok()) return InvalidArgument(Where(node, source) + ": " + s.message());
  }
  return Status::Ok();
}

template <HasFields T>
Result<T> LoadYamlString(const std::string& text, const std::string& source, T defaults = T{}) {
  OM_ASSIGN_OR_RETURN(YAML::Node node, ParseYaml(text, source));
  OM_RETURN_IF_ERROR(ReadNode(node, source, &defaults));
  return defaults;
}

template <HasFields T>
Result<T> LoadYamlFile(const std::string& path, T defaults = T{}) {
  OM_ASSIGN_OR_RETURN(YAML::Node node, ParseYamlFile(path));
  OM_RETURN_IF_ERROR(ReadNode(node, path, &defaults));
  return defaults;
}

}  // namespace omnimerge::config
