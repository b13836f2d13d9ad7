# Seed 000, second experiment: the map of lab G15 is preloaded; the robot
# starts in lab G10, explores it, heads out along the corridor and merges on
# reaching G15.
version: 1
name: seed000-exp2
description: "map of G15 preloaded, start in G10, merge on reaching G15"
world: floor
seed: 1

prepare:
  - name: G15
    start: {start: g15}
    route: [[9.0, 3.3], [10.6, 5.5], [10.6, 8.3], [8.8, 8.6], [2.4, 8.6], [2.0, 6.25], [9.2, 6.25], [9.2, 3.6], [3.0, 3.2]]
    duration: 250

run:
  name: explore
  start: {region: lab G10}
  from_nearest: true
  route: [[18.5, 3.2], [21.8, 3.2], [22.8, 4.5], [22.8, 6.7], [21.4, 6.8], [21.2, 7.9], [14.0, 7.8], [13.6, 4.5], [17.0, 4.1],
          [18.5, 3.2], [21.8, 3.2], [22.8, 4.5], [22.8, 6.7], [21.4, 6.8], [21.2, 7.9], [14.0, 7.8], [13.6, 4.5],
          [13.0, 3.0], [13.0, 1.0], [3.0, 1.0], [3.0, 3.0],
          [9.0, 3.3], [10.6, 5.5], [10.6, 8.3], [8.8, 8.6], [2.4, 8.6], [2.0, 6.25], [2.0, 3.5], [3.0, 3.0]]
  duration: 500
  preload: [G15]

expect:
  merges: 1
  false_merges: 0
