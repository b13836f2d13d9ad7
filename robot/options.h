// Options are plain structs with defaults, a Validate() and a field list.
//
// Every options struct in omnimerge looks like
//
//   struct PsmOptions {
//     int max_iterations = 30;   // iterations
//     double max_range = 4.0;    // m
//     Status Validate() const;   // names the wrong field and why
//     template <typename V> void Fields(V& v) {
//       v("max_iterations", max_iterations, "iterations");
//       v("max_range", max_range, "m");
//     }
//   };
//
// Fields() lists each field once with its unit; the one YAML loader
// (config/yaml_loader.h) walks it, so layers need no YAML dependency and every
// unknown key or wrong type is rejected with file:line.
#pragma once

#include <concepts>

#include "robot/status.h"

namespace omnimerge {

// Visitor that ignores every field: used only to probe for Fields().
struct NullFieldVisitor {
  template <typename T>
  void operator()(const char*, T&, const char*) {}
};

template <typename T>
concept Options = requires(T t, NullFieldVisitor v) {
  { t.Validate() } -> std::same_as<Status>;
  t.Fields(v);
};

template <typename T>
concept HasFields = requires(T t, NullFieldVisitor v) { t.Fields(v); };

}  // namespace omnimerge
