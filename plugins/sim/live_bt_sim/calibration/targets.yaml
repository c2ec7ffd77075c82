# The same placements as objects.yaml, as target locations for whole missions (calibration only).
name: calibration_targets
map: calibration_floor.vectormap.txt
target_size: [0.55, 0.35]
targets:
  wall 0.1 m: {x: 0.275, y: 3.0, yaw_deg: 90, difficulty: hard}
  slot desk-wall: {x: 3.875, y: 0.375, yaw_deg: 90, difficulty: hard}
  wall 0.2 m: {x: 11.625, y: 3.0, yaw_deg: 90, difficulty: hard}
  corner: {x: 6.375, y: 0.275, yaw_deg: 0, difficulty: hard}
  wall 0.3 m: {x: 17.0, y: 0.475, yaw_deg: 0, difficulty: hard}
  slot desk-wall north: {x: 2.125, y: 13.625, yaw_deg: 90, difficulty: hard}
  Open Floor: {x: 15.0, y: 3.5, yaw_deg: 0, difficulty: easy}
clutter: []
people: []
initial_conditions:
  - name: corridor
    a1: {x: 1.0, y: 7.4, yaw_deg: 0}
    hsr: {x: 1.0, y: 6.6, yaw_deg: 0}
  - name: east
    a1: {x: 23.0, y: 7.4, yaw_deg: 180}
    hsr: {x: 23.0, y: 6.6, yaw_deg: 180}
target_sets:
  - [wall 0.1 m, slot desk-wall]
  - [wall 0.2 m, corner]
  - [wall 0.3 m, slot desk-wall north]
