# LIVE on the simulator's slot calibration world (not a bench world): docs/results.md, calibration section.
name: live_slots
include: [../../missions/common/apartment_team.yaml]
world: ../../plugins/sim/live_bt_sim/calibration/slots.yaml
planner: {setting: lidar_cpp}
live:
  enabled: true
  min_priority_interval: 20.0
