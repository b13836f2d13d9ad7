// libFuzzer target: the world file loader (worlds/world_loader.h) on
// arbitrary YAML, and the top view of what it accepts
// (worlds/world_picture.h, on a small canvas). Bad input must come back as
// an error; an accepted world must have finite wall points. Inputs that name
// a device or a file outside the scratch folder are skipped (a mesh path
// could point at /dev/zero). Build and run with `make fuzz`.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "worlds/world_loader.h"
#include "worlds/world_picture.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace worlds = omnimerge::worlds;
  const std::string text(reinterpret_cast<const char*>(data), size);
  if (text.find('/') != std::string::npos || text.find('\\') != std::string::npos) return 0;
  auto world = worlds::ParseWorld(text, "/nonexistent-omnimerge-fuzz/world.yaml");
  if (!world.ok()) {
    if (world.status().message().empty()) __builtin_trap();
    return 0;
  }
  for (const auto& wall : world->walls) {
    for (const auto& p : wall.points) {
      if (!std::isfinite(p.x) || !std::isfinite(p.y)) __builtin_trap();
    }
  }
  (void)worlds::RenderWorldPicture(*world, {.px_per_m = 10, .margin_px = 4, .max_side_px = 256});
  return 0;
}
