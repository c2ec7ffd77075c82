# Calibration only (never a bench world): the calibration floor with a cabinet beside every desk, leaving
# 0.75 m slots 0.6-1.0 m deep; suitcases stand at the back of the slots, 0.1 m from the mapped lines.
name: calibration_slots
map: calibration_slots.vectormap.txt
target_size: [0.55, 0.35]
targets:
  South Slot 1: {x: 3.975, y: 0.275, yaw_deg: 0, difficulty: hard}
  North Slot 1: {x: 2.025, y: 13.725, yaw_deg: 0, difficulty: hard}
  South Slot 2: {x: 9.975, y: 0.275, yaw_deg: 0, difficulty: hard}
  North Slot 2: {x: 8.025, y: 13.725, yaw_deg: 0, difficulty: hard}
  South Slot 3: {x: 15.975, y: 0.275, yaw_deg: 0, difficulty: hard}
  North Slot 3: {x: 14.025, y: 13.725, yaw_deg: 0, difficulty: hard}
  South Slot 4: {x: 21.975, y: 0.275, yaw_deg: 0, difficulty: hard}
  North Slot 4: {x: 20.025, y: 13.725, yaw_deg: 0, difficulty: hard}
clutter: []
people: []
initial_conditions:
  - name: corridor west
    a1: {x: 1.0, y: 7.4, yaw_deg: 0}
    hsr: {x: 1.0, y: 6.6, yaw_deg: 0}
  - name: corridor east
    a1: {x: 23.0, y: 7.4, yaw_deg: 180}
    hsr: {x: 23.0, y: 6.6, yaw_deg: 180}
  - name: rooms
    a1: {x: 3.0, y: 3.0, yaw_deg: 90}
    hsr: {x: 21.0, y: 11.0, yaw_deg: -90}
target_sets:
  - [South Slot 1, North Slot 3]
  - [South Slot 2, North Slot 4]
  - [South Slot 3, North Slot 1]
  - [South Slot 4, North Slot 2]
