# LIVE's perception calibration scenario on the calibration floor (not a bench world): suitcase-sized
# unmapped boxes left the way people leave them, against walls at 0.1 / 0.2 / 0.3 m, in a slot between a
# desk and a wall, in a corner, and in open floor (benchmarks/live_beside_walls.py).
name: calibration_objects
map: calibration_floor.vectormap.txt
target_size: [0.55, 0.35]
targets:
  Open Floor: {x: 15.0, y: 3.5, yaw_deg: 0, difficulty: easy}
clutter:
  - {name: wall 0.1 m, box: {x: 0.275, y: 3.0, yaw_deg: 90, length: 0.55, width: 0.35}}
  - {name: slot desk-wall, box: {x: 3.875, y: 0.375, yaw_deg: 90, length: 0.55, width: 0.35}}
  - {name: wall 0.2 m, box: {x: 11.625, y: 3.0, yaw_deg: 90, length: 0.55, width: 0.35}}
  - {name: corner, box: {x: 6.375, y: 0.275, yaw_deg: 0, length: 0.55, width: 0.35}}
  - {name: wall 0.3 m, box: {x: 17.0, y: 0.475, yaw_deg: 0, length: 0.55, width: 0.35}}
  - {name: slot desk-wall north, box: {x: 2.125, y: 13.625, yaw_deg: 90, length: 0.55, width: 0.35}}
people: []
initial_conditions:
  - name: corridor
    hsr: {x: 1.0, y: 7.0, yaw_deg: 0}
    a1: {x: 1.0, y: 7.4, yaw_deg: 0}
target_sets:
  - [Open Floor]
