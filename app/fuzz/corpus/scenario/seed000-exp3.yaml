# Seed 000, third experiment: four non-overlapping maps (lab G10, lab G15, the
# high-voltage lab, room G13) are built by earlier runs and preloaded; the
# robot starts at a random place in G10 and tours G10, G15 and G13. Three
# merges are expected (G10, G15, G13); the high-voltage lab's door is closed,
# so its map cannot be merged, yet it stays loaded to add ambiguity.
version: 1
name: seed000-exp3
description: "four preloaded maps, start in G10, three merges, no false merge"
world: floor
seed: 1

prepare:
  - name: G10
    start: {start: g10}
    route: [[18.5, 3.2], [21.8, 3.2], [22.8, 4.5], [22.8, 6.7], [21.4, 6.8], [21.2, 7.9], [14.0, 7.8], [13.6, 4.5], [17.0, 4.1]]
    duration: 200
  - name: G15
    start: {start: g15}
    route: [[9.0, 3.3], [10.6, 5.5], [10.6, 8.3], [8.8, 8.6], [2.4, 8.6], [2.0, 6.25], [9.2, 6.25], [9.2, 3.6], [3.0, 3.2]]
    duration: 250
  - name: high-voltage lab
    start: {start: high-voltage lab}
    route: [[14.8, -1.2], [15.0, -3.0], [12.0, -4.8], [8.8, -5.2], [8.7, -1.2], [11.0, -1.0]]
    duration: 200
  - name: G13
    start: {start: g13}
    route: [[1.5, -1.0], [1.2, -4.3], [4.8, -4.3], [5.0, -1.2], [2.5, -0.8]]
    duration: 150

run:
  name: explore
  start: {region: lab G10}
  from_nearest: true
  # The G10 loop twice: from the waypoint nearest the random start, at least
  # one full loop of G10 before the robot heads out.
  route: [[18.5, 3.2], [21.8, 3.2], [22.8, 4.5], [22.8, 6.7], [21.4, 6.8], [21.2, 7.9], [14.0, 7.8], [13.6, 4.5], [17.0, 4.1],
          [18.5, 3.2], [21.8, 3.2], [22.8, 4.5], [22.8, 6.7], [21.4, 6.8], [21.2, 7.9], [14.0, 7.8], [13.6, 4.5],
          [13.0, 3.0], [13.0, 1.0], [3.0, 1.0], [3.0, 3.0],
          [9.0, 3.3], [10.6, 5.5], [10.6, 8.3], [8.8, 8.6], [2.4, 8.6], [2.0, 6.25], [2.0, 3.5], [3.0, 3.0],
          [3.0, 1.0], [3.0, -1.0], [1.5, -1.2], [1.2, -4.3], [4.8, -4.3], [5.0, -1.2], [3.0, -0.8]]
  duration: 600
  preload: [G10, G15, high-voltage lab, G13]

expect:
  merges: 3
  false_merges: 0
