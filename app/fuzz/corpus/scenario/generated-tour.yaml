# A world that is in no file: the procedural floor of seed 77
# (worlds/generator.h). An earlier run tours it from a random place in the
# corridor for 150 s; the robot then starts again at another random place in
# the corridor and tours every reachable room. Routes are planned
# (tour: true, worlds/route_planner.h), so the same file works for any world:
# change `world` to another generated:<seed> or a world file.
version: 1
name: generated-tour
description: "procedural floor, a partial tour then a full one: one merge, no false merge"
world: generated:77
seed: 1

prepare:
  - name: first
    start: {region: corridor}
    tour: true
    duration: 150

run:
  name: second
  start: {region: corridor}
  tour: true
  duration: 400
  preload: [first]

expect:
  merges: 1
  false_merges: 0
