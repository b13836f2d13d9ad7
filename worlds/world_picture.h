// Top-down picture of a world (omnimerge world show): 1 m grid, regions
// (tinted, named), walls in their material colour, closed doors red, open
// doors as green lines across the opening, furniture (tables as a top outline
// with legs), imported meshes as their footprint, start poses as a robot disc
// with a heading tick and name, and a 1 m scale bar.
#pragma once

#include <cstdint>
#include <vector>

#include "robot/status.h"
#include "worlds/world.h"

namespace omnimerge::worlds {

struct PictureOptions {
  double px_per_m = 40;     // px per m
  int margin_px = 24;       // px around the world bounds
  bool labels = true;       // region and start-pose names
  int max_side_px = 8000;   // px; px_per_m is reduced to fit

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("px_per_m", px_per_m, "px/m");
    v("margin_px", margin_px, "px");
    v("labels", labels, "bool");
    v("max_side_px", max_side_px, "px");
  }
};

// The picture as PNG bytes (write it with WriteFileAtomically).
Result<std::vector<uint8_t>> RenderWorldPicture(const World& world, const PictureOptions& options = {});

}  // namespace omnimerge::worlds
