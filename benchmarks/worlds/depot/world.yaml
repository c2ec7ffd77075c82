# Nav2's depot (ROS map_server occupancy map, 0.05 m cells; walls extracted into segments) for
# benchmarks/mission_realtime.py: many short extracted segments, not a bench world
# (difficulty classes not measured by the suite rule).
name: depot
map: ../../../../shared/data/nav2_maps/depot.yaml

target_size: [0.55, 0.35]

targets:
  Pallet Row Gap: {x: 18.6, y: 4.35, yaw_deg: 0, difficulty: medium}
  North East Floor: {x: 27.0, y: 13.0, yaw_deg: 0, difficulty: easy}

initial_conditions:
  - name: IC1
    a1:  {x: 3.0, y: 8.0, yaw_deg: 0}
    hsr: {x: 5.2, y: 8.0, yaw_deg: 0}
  - name: IC2
    a1:  {x: 29.0, y: 1.5, yaw_deg: 180}
    hsr: {x: 3.0, y: 14.0, yaw_deg: 0}

target_sets:
  - [Pallet Row Gap, North East Floor]
