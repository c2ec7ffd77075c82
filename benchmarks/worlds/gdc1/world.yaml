# GDC1 (AMRL vector map of an office floor, 1239 segments, ../shared/data/amrl_maps) for
# benchmarks/mission_realtime.py: a big vector map, not a bench world
# (difficulty classes not measured by the suite rule).
# The robots start in the northern building (about 83 m x 20 m); the targets are in its west and east rooms.
name: gdc1
map: ../../../../shared/data/amrl_maps/GDC1.vectormap.txt

target_size: [0.55, 0.35]

targets:
  West Room Floor: {x: -38.0, y: 10.0, yaw_deg: 0, difficulty: easy}
  East Room Floor: {x: 33.0, y: 16.0, yaw_deg: 0, difficulty: easy}

initial_conditions:
  - name: IC1
    a1:  {x: -2.0, y: 8.75, yaw_deg: 0}
    hsr: {x: 0.2, y: 8.75, yaw_deg: 0}
  - name: IC2
    a1:  {x: -30.0, y: 8.0, yaw_deg: 0}
    hsr: {x: 30.0, y: 8.75, yaw_deg: 180}

target_sets:
  - [West Room Floor, East Room Floor]
