# The simulator's calibration floor: not a bench world. A 24 m x 14 m office floor drawn for calibration
# only: a 2 m corridor, eight 6 m x 6 m rooms behind 0.9 m doors, a mapped desk block and a corner cabinet
# in each room. Scenarios of benchmarks/sim_calibration.py drive it (random goals, coverage-like lanes
# ending at walls, a corridor with an unmapped box); no bench setting is ever run here.
name: calibration_floor
map: calibration_floor.vectormap.txt
target_size: [0.55, 0.35]
targets:
  Corridor Middle: {x: 12.0, y: 7.0, yaw_deg: 0, difficulty: easy}
clutter:
  - {name: corridor box, box: {x: 18.0, y: 6.6, yaw_deg: 0, length: 0.5, width: 0.5}}
people: []
initial_conditions:
  - name: west
    a1:  {x: 1.0, y: 7.3, yaw_deg: 0}
    hsr: {x: 1.0, y: 6.7, yaw_deg: 0}
  - name: room
    a1:  {x: 3.0, y: 3.0, yaw_deg: 90}
    hsr: {x: 9.0, y: 11.0, yaw_deg: -90}
target_sets:
  - [Corridor Middle]
