#include "render/lighting.h"

#include <algorithm>
#include <cmath>

namespace omnimerge::render {

Status LightingOptions::Validate() const {
  if (!(std::isfinite(intensity) && intensity >= 0)) {
    return InvalidArgument("lighting.intensity must be >= 0, got " + std::to_string(intensity));
  }
  if (tint.size() != 3) return InvalidArgument("lighting.tint must be [r, g, b]");
  for (double t : tint) {
    if (!(std::isfinite(t) && t >= 0)) return InvalidArgument("lighting.tint entries must be >= 0");
  }
  if (!(std::isfinite(exposure) && exposure > 0)) {
    return InvalidArgument("lighting.exposure must be > 0, got " + std::to_string(exposure));
  }
  return Status::Ok();
}

ShadingLights MakeShadingLights(const Scene& scene, const LightingOptions& o) {
  ShadingLights out;
  out.exposure = static_cast<float>(o.exposure);
  out.unlit = scene.lights.empty();
  const float scale = static_cast<float>(o.intensity);
  for (const Light& l : scene.lights) {
    Vec3f radiance;
    for (int k = 0; k < 3; ++k) radiance[k] = l.intensity * l.color[k] * scale * static_cast<float>(o.tint[k]);
    if (l.kind == Light::Kind::kAmbient) {
      for (int k = 0; k < 3; ++k) out.ambient[k] += radiance[k];
      continue;
    }
    if (o.lamps_off) continue;
    ShadingLights::Lamp lamp;
    lamp.directional = l.kind == Light::Kind::kDirectional;
    lamp.radiance = radiance;
    if (lamp.directional) {
      const Vec3f& d = l.direction_W;
      const float len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      lamp.position_or_direction = len > 0 ? Vec3f{d[0] / len, d[1] / len, d[2] / len} : Vec3f{0, 0, -1};
    } else {
      lamp.position_or_direction = l.position_W;
    }
    out.lamps.push_back(lamp);
  }
  if (out.unlit) out.ambient = {scale * static_cast<float>(o.tint[0]), scale * static_cast<float>(o.tint[1]),
                                scale * static_cast<float>(o.tint[2])};
  return out;
}

Vec3f Shade(const ShadingLights& lights, const Vec3f& albedo, const Vec3f& p, Vec3f n,
            const Vec3f& eye) {
  const Vec3f to_eye{eye[0] - p[0], eye[1] - p[1], eye[2] - p[2]};
  if (n[0] * to_eye[0] + n[1] * to_eye[1] + n[2] * to_eye[2] < 0) n = {-n[0], -n[1], -n[2]};
  Vec3f L = lights.ambient;
  for (const ShadingLights::Lamp& lamp : lights.lamps) {
    float w;
    if (lamp.directional) {
      const Vec3f& d = lamp.position_or_direction;
      w = std::max(0.0f, -(n[0] * d[0] + n[1] * d[1] + n[2] * d[2]));
    } else {
      const Vec3f l{lamp.position_or_direction[0] - p[0], lamp.position_or_direction[1] - p[1],
                    lamp.position_or_direction[2] - p[2]};
      const float d2 = l[0] * l[0] + l[1] * l[1] + l[2] * l[2];
      const float d = std::sqrt(d2);
      const float ndl = d > 0 ? (n[0] * l[0] + n[1] * l[1] + n[2] * l[2]) / d : 0.0f;
      w = std::max(0.0f, ndl) / (1.0f + d2 / (kLightFalloffM * kLightFalloffM));
    }
    for (int k = 0; k < 3; ++k) L[k] += w * lamp.radiance[k];
  }
  Vec3f c;
  for (int k = 0; k < 3; ++k) c[k] = std::clamp(lights.exposure * albedo[k] * L[k], 0.0f, 1.0f);
  return c;
}

}  // namespace omnimerge::render
