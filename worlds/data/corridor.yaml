# "corridor": a long featureless corridor (40 m x 2 m interior, plain walls),
# the extreme case seed 000 names as the limit of laser scan matching: every
# scan along it looks the same. Interior x in [0, 40], y in [0, 2].
# Format: docs/worlds.md.
version: 1
name: corridor
description: "Long featureless corridor, 40 x 2 m"
wall_height: 2.6
wall_thickness: 0.1
floor_material: floor
ceiling_material: ceiling
materials:
  - {name: wall, color: [0.88, 0.87, 0.82]}
  - {name: floor, color: [0.55, 0.55, 0.53]}
  - {name: ceiling, color: [0.95, 0.95, 0.95]}
walls:
  - {name: outline, points: [[-0.05, -0.05], [40.05, -0.05], [40.05, 2.05], [-0.05, 2.05]], closed: true, material: wall}
lights:
  - {name: west, position: [5, 1, 2.5]}
  - {name: centre, position: [20, 1, 2.5]}
  - {name: east, position: [35, 1, 2.5]}
regions:
  - {name: corridor, polygon: [[0, 0], [40, 0], [40, 2], [0, 2]]}
start_poses:
  - {name: west, pose: [1, 1, 0]}
  - {name: centre, pose: [20, 1, 0]}
  - {name: east, pose: [39, 1, 3.14159265]}
