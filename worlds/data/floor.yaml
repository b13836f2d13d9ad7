# "floor": one building floor modelled on the experiments of seed 000
# (Tungadi et al.): lab G15 and its neighbour lab G10 north of a corridor,
# room G13, a high-voltage lab whose door is closed (the robot is denied
# access, so it is unreachable), room G11 and two side corridors to the south.
#
# Perceptual aliasing, as in the seeds: the two T-junctions where the side
# corridors leave the main corridor (x = 7 and x = 17) are geometrically the
# same within 3 m (no door nearer than 4 m, same 2 m openings, same dead ends)
# and differ only in texture (red bricks vs blue stripes); the north-west
# corners of G15 and G10 hold the same cabinets in the same place, with
# different wall, floor and cabinet textures.
#
# Coordinates: W, metres; the corridor runs along x from 0 to 26 with y in
# [0, 2]; wall centre lines on the room boundaries. Format: docs/worlds.md.
version: 1
name: floor
description: "Building floor of seed 000: labs G15, G10, room G13, closed high-voltage lab, G11, corridor"
wall_height: 2.6
wall_thickness: 0.12
floor_material: corridor_floor
ceiling_material: ceiling

materials:
  - {name: plaster, color: [0.9, 0.88, 0.8]}
  - {name: ceiling, color: [0.96, 0.96, 0.95]}
  - {name: corridor_floor, pattern: noise, color: [0.62, 0.62, 0.6], color2: [0.48, 0.48, 0.47], period: 1.0, seed: 11}
  - {name: g15_wall, pattern: noise, color: [0.72, 0.82, 0.7], color2: [0.55, 0.7, 0.55], period: 1.5, seed: 15}
  - {name: g10_wall, pattern: stripes, color: [0.86, 0.8, 0.66], color2: [0.7, 0.62, 0.46], period: 1.2, seed: 1}
  - {name: g13_wall, color: [0.9, 0.74, 0.74]}
  - {name: hv_wall, pattern: stripes, color: [0.92, 0.8, 0.12], color2: [0.15, 0.15, 0.15], period: 0.8, seed: 0}
  - {name: g11_wall, pattern: noise, color: [0.85, 0.78, 0.68], color2: [0.75, 0.66, 0.55], period: 2.0, seed: 111}
  - {name: bricks_red, pattern: bricks, color: [0.66, 0.26, 0.2], color2: [0.82, 0.8, 0.76], period: 1.0, seed: 3}
  - {name: stripes_blue, pattern: stripes, color: [0.3, 0.4, 0.82], color2: [0.86, 0.86, 0.92], period: 0.6, seed: 5}
  - {name: g15_floor, pattern: checker, color: [0.72, 0.72, 0.72], color2: [0.45, 0.45, 0.45], period: 0.6}
  - {name: g10_floor, pattern: wood, color: [0.62, 0.46, 0.3], color2: [0.45, 0.3, 0.2], period: 1.0, seed: 7}
  - {name: g13_floor, pattern: noise, color: [0.3, 0.36, 0.6], color2: [0.2, 0.24, 0.45], period: 0.8, seed: 13}
  - {name: hv_floor, color: [0.5, 0.5, 0.52]}
  - {name: g11_floor, pattern: checker, color: [0.6, 0.5, 0.4], color2: [0.42, 0.34, 0.26], period: 0.8}
  - {name: wood_desk, pattern: wood, color: [0.7, 0.52, 0.32], color2: [0.52, 0.36, 0.2], period: 0.8, seed: 21}
  - {name: grey_cabinet, color: [0.55, 0.58, 0.62]}
  - {name: green_cabinet, color: [0.3, 0.55, 0.35]}
  - {name: white_bench, color: [0.92, 0.92, 0.9]}
  - {name: black_bin, color: [0.08, 0.08, 0.08], reflectivity: 0.2}
  - {name: concrete, pattern: noise, color: [0.7, 0.7, 0.68], color2: [0.6, 0.6, 0.58], period: 0.5, seed: 31}
  - {name: hazard_orange, color: [0.95, 0.5, 0.1]}
  - {name: door_wood, pattern: wood, color: [0.6, 0.42, 0.25], color2: [0.45, 0.3, 0.18], period: 1.0, seed: 41}
  - {name: hv_door, color: [0.8, 0.1, 0.1]}
  - {name: chair_plastic, color: [0.2, 0.3, 0.7]}

walls:
  # North of the corridor: lab G15 (x 0..12) and lab G10 (x 12..26), y 2..10.
  - {name: g15_outer, points: [[12, 10], [0, 10], [0, 2]], material: g15_wall}
  - {name: g15_corridor, points: [[0, 2], [12, 2]], material: g15_wall}
  - {name: g15_g10, points: [[12, 2], [12, 10]], material: g10_wall}
  - {name: g10_outer, points: [[12, 10], [26, 10], [26, 2]], material: g10_wall}
  - {name: g10_corridor, points: [[12, 2], [26, 2]], material: g10_wall}
  - {name: g10_niche, points: [[22, 10], [22, 7.2]], material: g10_wall}
  # Building ends and the south back wall.
  - {name: west_end, points: [[0, 2], [0, -6]], material: plaster}
  - {name: east_end, points: [[26, 2], [26, -6]], material: plaster}
  - {name: south_back, points: [[0, -6], [26, -6]], material: plaster}
  # South of the corridor: G13 (x 0..6), side corridor A (6..8), high-voltage
  # lab (8..16), side corridor B (16..18), G11 (18..26), y -6..0. Side
  # corridor walls start at y = 0.06 so the corridor face has no notch.
  - {name: g13_corridor, points: [[0, 0], [6, 0]], material: g13_wall}
  - {name: side_a_west, points: [[6, 0.06], [6, -6]], material: bricks_red}
  - {name: side_a_east, points: [[8, 0.06], [8, -6]], material: bricks_red}
  - {name: hv_corridor, points: [[8, 0], [16, 0]], material: hv_wall}
  - {name: side_b_west, points: [[16, 0.06], [16, -6]], material: stripes_blue}
  - {name: side_b_east, points: [[18, 0.06], [18, -6]], material: stripes_blue}
  - {name: g11_corridor, points: [[18, 0], [26, 0]], material: g11_wall}

doors:
  - {name: lab G15, wall: g15_corridor, center: [3, 2], width: 0.9, material: door_wood}
  - {name: lab G10, wall: g10_corridor, center: [13, 2], width: 0.9, material: door_wood}
  - {name: room G13, wall: g13_corridor, center: [3, 0], width: 0.9, material: door_wood}
  - {name: high-voltage lab, wall: hv_corridor, center: [12, 0], width: 1.2, open: false, material: hv_door}
  - {name: room G11, wall: g11_corridor, center: [23, 0], width: 0.9, material: door_wood}

furniture:
  # Lab G15 (interior x 0.06..11.94, y 2.06..9.94). North-west corner cabinets:
  # the same geometry as in G10's north-west corner.
  - {name: g15 cabinet nw, shape: box, pose: [0.8, 9.65, 0], size: [1.2, 0.5, 1.9], material: grey_cabinet}
  - {name: g15 cabinet w, shape: box, pose: [0.35, 8.6, 0], size: [0.5, 1.0, 1.9], material: grey_cabinet}
  - {name: g15 bench 1, shape: table, pose: [4, 5, 0], size: [2.4, 0.8, 0.9], material: white_bench}
  - {name: g15 bench 2, shape: table, pose: [7.2, 5, 0], size: [2.4, 0.8, 0.9], material: white_bench}
  - {name: g15 bench 3, shape: table, pose: [4, 7.5, 0], size: [2.4, 0.8, 0.9], material: white_bench}
  - {name: g15 bench 4, shape: table, pose: [7.2, 7.5, 0], size: [2.4, 0.8, 0.9], material: white_bench}
  - {name: g15 column, shape: cylinder, pose: [9.8, 6.2, 0], radius: 0.25, size: [0.5, 0.5, 2.6], material: concrete}
  - {name: g15 bin, shape: cylinder, pose: [11.5, 2.55, 0], radius: 0.2, size: [0.4, 0.4, 0.6], material: black_bin}
  - {name: g15 desk, shape: box, pose: [11.45, 8.5, 0], size: [0.8, 1.6, 0.75], material: wood_desk}
  - {name: g15 chair, shape: mesh, mesh: meshes/chair.obj, pose: [4, 4.3, 1.5707963], material: chair_plastic}
  - {name: g15 shelf e, shape: box, pose: [11.7, 4.8, 0], size: [0.4, 1.8, 1.6], material: green_cabinet}
  # Lab G10 (interior x 12.06..25.94, y 2.06..9.94).
  - {name: g10 cabinet nw, shape: box, pose: [12.8, 9.65, 0], size: [1.2, 0.5, 1.9], material: green_cabinet}
  - {name: g10 cabinet w, shape: box, pose: [12.35, 8.6, 0], size: [0.5, 1.0, 1.9], material: green_cabinet}
  - {name: g10 table 1, shape: table, pose: [16, 6, 0], size: [1.8, 0.9, 0.75], material: wood_desk}
  - {name: g10 table 2, shape: table, pose: [19.2, 6, 0], size: [1.8, 0.9, 0.75], material: wood_desk}
  - {name: g10 table 3, shape: table, pose: [24.2, 5.0, 1.5707963], size: [2.0, 0.9, 0.75], material: white_bench}
  - {name: g10 bookshelf, shape: box, pose: [17.5, 9.7, 0], size: [3.0, 0.4, 2.0], material: wood_desk}
  - {name: g10 column, shape: cylinder, pose: [20, 4, 0], radius: 0.25, size: [0.5, 0.5, 2.6], material: concrete}
  - {name: g10 crate 1, shape: box, pose: [14.8, 3.0, 0.3], size: [0.6, 0.6, 0.6], material: hazard_orange}
  - {name: g10 crate 2, shape: box, pose: [24.5, 9.2, 0], size: [0.8, 0.8, 1.0], material: grey_cabinet}
  - {name: g10 chair, shape: mesh, mesh: meshes/chair.obj, pose: [16, 5.2, 1.5707963], material: chair_plastic}
  # Room G13 (interior x 0.06..5.94, y -5.94..-0.06).
  - {name: g13 desk 1, shape: box, pose: [1.5, -5.3, 0], size: [1.4, 0.7, 0.75], material: wood_desk}
  - {name: g13 desk 2, shape: box, pose: [4.2, -5.3, 0], size: [1.4, 0.7, 0.75], material: wood_desk}
  - {name: g13 shelf, shape: box, pose: [0.3, -3, 0], size: [0.4, 1.8, 1.8], material: grey_cabinet}
  - {name: g13 round table, shape: cylinder, pose: [3.6, -2.8, 0], radius: 0.5, size: [1, 1, 0.72], material: white_bench}
  # High-voltage lab (interior x 8.06..15.94): unreachable.
  - {name: hv transformer 1, shape: box, pose: [10, -4, 0], size: [1.5, 1.2, 1.6], material: hazard_orange}
  - {name: hv transformer 2, shape: box, pose: [14, -4.5, 0.4], size: [1.2, 1.0, 1.4], material: hazard_orange}
  - {name: hv coil, shape: cylinder, pose: [12.5, -2.6, 0], radius: 0.4, size: [0.8, 0.8, 1.8], material: grey_cabinet}
  # Room G11 (interior x 18.06..25.94).
  - {name: g11 shelf s, shape: box, pose: [20, -5.65, 0], size: [3.0, 0.5, 2.0], material: grey_cabinet}
  - {name: g11 shelf e, shape: box, pose: [25.65, -3, 0], size: [0.5, 2.5, 2.0], material: wood_desk}
  - {name: g11 table, shape: table, pose: [21.5, -3, 0.3], size: [1.6, 0.8, 0.75], material: white_bench}
  # Corridor: a bench well away from the junctions.
  - {name: corridor bench, shape: box, pose: [24.3, 1.72, 0], size: [1.5, 0.4, 0.45], material: wood_desk}

lights:
  - {name: g15, position: [6, 6, 2.5]}
  - {name: g10, position: [19, 6, 2.5]}
  - {name: g13, position: [3, -3, 2.5]}
  - {name: hv, position: [12, -3, 2.5], intensity: 0.6}
  - {name: g11, position: [22, -3, 2.5]}
  - {name: corridor west, position: [4, 1, 2.5], intensity: 0.7}
  - {name: corridor mid, position: [13, 1, 2.5], intensity: 0.7}
  - {name: corridor east, position: [22, 1, 2.5], intensity: 0.7}
  - {name: ambient, kind: ambient, intensity: 0.25}

regions:
  - {name: lab G15, polygon: [[0, 2], [12, 2], [12, 10], [0, 10]], floor_material: g15_floor}
  - {name: lab G10, polygon: [[12, 2], [26, 2], [26, 10], [12, 10]], floor_material: g10_floor}
  - {name: corridor, polygon: [[0, 0], [26, 0], [26, 2], [0, 2]]}
  - {name: room G13, polygon: [[0, -6], [6, -6], [6, 0], [0, 0]], floor_material: g13_floor}
  - {name: side corridor A, polygon: [[6, -6], [8, -6], [8, 0], [6, 0]]}
  - {name: high-voltage lab, polygon: [[8, -6], [16, -6], [16, 0], [8, 0]], floor_material: hv_floor}
  - {name: side corridor B, polygon: [[16, -6], [18, -6], [18, 0], [16, 0]]}
  - {name: room G11, polygon: [[18, -6], [26, -6], [26, 0], [18, 0]], floor_material: g11_floor}

start_poses:
  - {name: g15, pose: [6, 3.5, 1.5707963]}
  - {name: g10, pose: [17.5, 4, 0]}
  - {name: g13, pose: [2.5, -2, -1.5707963]}
  - {name: g11, pose: [22, -1.5, 0]}
  - {name: high-voltage lab, pose: [11, -1.5, 0]}
  - {name: corridor, pose: [1.5, 1, 0]}
  - {name: junction A, pose: [7, 1, -1.5707963]}
  - {name: junction B, pose: [17, 1, -1.5707963]}
