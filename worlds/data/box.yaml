# A plain box room for tests: interior exactly [0, 6] x [0, 4] m, walls 0.1 m
# thick and 2.5 m high, each wall a different plain colour (camera tests).
# Format: docs/worlds.md.
version: 1
name: box
description: "Plain 6 x 4 m box room, one colour per wall"
wall_height: 2.5
wall_thickness: 0.1
floor_material: floor
ceiling_material: ceiling
materials:
  - {name: floor, color: [0.55, 0.55, 0.55]}
  - {name: ceiling, color: [0.95, 0.95, 0.95]}
  - {name: red, color: [0.8, 0.15, 0.15]}
  - {name: green, color: [0.15, 0.7, 0.2]}
  - {name: blue, color: [0.15, 0.25, 0.8]}
  - {name: yellow, color: [0.85, 0.8, 0.15]}
walls:
  - {name: south, points: [[-0.1, -0.05], [6.1, -0.05]], material: red}
  - {name: east, points: [[6.05, -0.1], [6.05, 4.1]], material: green}
  - {name: north, points: [[6.1, 4.05], [-0.1, 4.05]], material: blue}
  - {name: west, points: [[-0.05, 4.1], [-0.05, -0.1]], material: yellow}
lights:
  - {name: centre, kind: point, position: [3, 2, 2.4]}
regions:
  - {name: box, polygon: [[0, 0], [6, 0], [6, 4], [0, 4]]}
start_poses:
  - {name: centre, pose: [3, 2, 0]}
  - {name: corner, pose: [1, 1, 0.7853981633974483]}
