version: 1
name: room
wall_height: 2.5
wall_thickness: 0.1
materials:
  - {name: red, color: [0.8, 0.15, 0.15], reflectivity: 0.5}
  - {name: check, pattern: checker, color: [1, 1, 1], color2: [0, 0, 0], period: 0.5}
walls:
  - {name: south, points: [[0, 0], [4, 0], [4, 3], [0, 3]], closed: true, material: red}
  - {name: inner, points: [[1, 1], [2, 1.5]], thickness: 0.2, height: 1.0, material: check}
doors:
  - {name: d, wall: south, center: [1.0, 0], width: 0.9, open: true}
furniture:
  - {name: table, shape: table, pose: [2, 2, 0.3], size: [1, 0.6, 0.75]}
  - {name: bin, shape: cylinder, pose: [3, 2.5, 0], radius: 0.2, size: [0.4, 0.4, 0.6]}
lights:
  - {name: l, kind: point, position: [2, 1.5, 2.4]}
regions:
  - {name: room, polygon: [[0, 0], [4, 0], [4, 3], [0, 3]]}
start_poses:
  - {name: s, pose: [1, 2, 0]}
