# Visual CPP on the simulator's slot calibration world (not a bench world): docs/results.md, calibration section.
name: visual_slots
include: [../../missions/common/apartment_team.yaml]
world: ../../plugins/sim/live_bt_sim/calibration/slots.yaml
planner: {setting: visual_cpp}
live:
  enabled: false
