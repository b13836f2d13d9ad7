// Lighting and exposure options, and the shading formula of render/scene.h
// evaluated on the CPU (the GL fragment shader in omni_camera.cc evaluates
// the same expression; ray_tracer.cc uses this one).
#pragma once

#include <vector>

#include "render/scene.h"

namespace omnimerge::render {

// Robustness knobs: a changed lighting must not change where things are.
struct LightingOptions {
  double intensity = 1.0;                  // scale of every light, ambient included (>= 0)
  std::vector<double> tint = {1, 1, 1};    // [r, g, b] multiplier of every light's colour (>= 0)
  bool lamps_off = false;                  // drop point and directional lights (ambient stays)
  double exposure = 1.0;                   // camera gain on the shaded colour (> 0)

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("intensity", intensity, "relative");
    v("tint", tint, "[r, g, b]");
    v("lamps_off", lamps_off, "bool");
    v("exposure", exposure, "gain");
  }
};

// The lights after LightingOptions, as both renderers consume them.
struct ShadingLights {
  Vec3f ambient{0, 0, 0};             // summed ambient I c
  struct Lamp {
    bool directional = false;
    Vec3f position_or_direction{0, 0, 0};  // m in W (point) or unit direction of travel
    Vec3f radiance{0, 0, 0};               // I c
  };
  std::vector<Lamp> lamps;            // at most kMaxLights
  bool unlit = false;                 // the scene has no lights at all: L = 1
  float exposure = 1.0f;
};

ShadingLights MakeShadingLights(const Scene& scene, const LightingOptions& options);

// The formula of render/scene.h: albedo = material colour x texture sample,
// p the surface point, n its normal (any side), eye the viewer. Clamped.
Vec3f Shade(const ShadingLights& lights, const Vec3f& albedo, const Vec3f& p, Vec3f n,
            const Vec3f& eye);

}  // namespace omnimerge::render
