// Small scenes built in code: the render tests, `omnimerge render --world
// box_room` and the benchmark use them.
#pragma once

#include "render/scene.h"

namespace omnimerge::render {

// Wall colours of ColouredBoxRoom: east red, north green, west blue, south yellow.
inline constexpr Vec3f kEastColor{1, 0, 0}, kNorthColor{0, 1, 0}, kWestColor{0, 0, 1},
    kSouthColor{1, 1, 0};

// Box room x in [-2, 3], y in [-1.5, 2.5], 2.5 m high, plain coloured walls,
// grey checker floor (0.5 m cells), light grey ceiling.
Scene ColouredBoxRoom();

// The same room with every surface textured (checkerboards of several
// frequencies tinted by the wall colour) and an asymmetric box, so that
// images have detail at every azimuth (agreement and rotation tests).
Scene TexturedBoxRoom();

}  // namespace omnimerge::render
