# Seed 000, first experiment: a partial map of lab G15 (its southern half),
# then a restart at a random place in G15 heading the other way round; the
# robot must find that it is in the mapped part and merge.
version: 1
name: seed000-exp1
description: "partial map of G15, restart at a random place in G15, merge"
world: floor
seed: 1

prepare:
  - name: G15-partial
    start: {start: g15}
    route: [[9.0, 3.3], [10.6, 5.5], [9.2, 6.25], [2.0, 6.25], [2.0, 3.5], [3.0, 3.2], [8.0, 3.3]]
    duration: 200

run:
  name: restart
  start: {region: lab G15}
  from_nearest: true
  # Counter-clockwise this time, twice round, so the whole lab is covered.
  route: [[3.0, 3.2], [2.0, 3.5], [2.0, 6.25], [2.4, 8.6], [8.8, 8.6], [10.6, 8.3], [10.6, 5.5], [9.0, 3.3],
          [3.0, 3.2], [2.0, 3.5], [2.0, 6.25], [2.4, 8.6], [8.8, 8.6], [10.6, 8.3], [10.6, 5.5], [9.0, 3.3]]
  duration: 400
  preload: [G15-partial]

expect:
  merges: 1
  false_merges: 0
