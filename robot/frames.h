// Frame glossary for every transform in omnimerge.
//
// A transform is named X_AB: the pose of frame B expressed in frame A, so that
// X_AC = X_AB * X_BC reads right and a point p_B in frame B maps to
// p_A = X_AB * p_B. Letters used throughout the code base:
//
//   W  world (simulator ground truth; never seen by nav/)
//   M  map (the frame of one SLAM map; a merge finds X_M1M2)
//   O  odometry (where wheel odometry started integrating)
//   B  base (robot body: origin between the wheels, x forward, y left, z up)
//   L  laser (a range finder's scan origin; x = beam at angle 0)
//   C  camera (catadioptric camera / mirror axis)
//   S  any sensor (laser or camera) when the kind does not matter
//   R  reference scan (a SLAM landmark: the pose of the base when it was taken)
//
// Angles are radians, counter-clockwise positive, x forward. Lengths are metres.
#pragma once
