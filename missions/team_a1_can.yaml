# The `live` mission with the A1 on its real plugin instead of the simulator: one word differs (plugin: a1).
# The A1 plugin drives the base over CAN (python-can, frames in live_bt_a1/a1_base.dbc) with the carrot
# planner and its safety layer; on python-can's in-process `virtual` interface (the default) an emulated
# base answers on the far side of the bus. The HSR stays simulated. On the robot, give the bus instead:
#   params: {can: {interface: socketcan, channel: can0}}
# The same swap from the command line on any mission: live-bt run live --robot a1=a1
name: team_a1_can
description: live with the A1 on the CAN adapter (emulated base) and the HSR in simulation
include: [live.yaml]

# the team of common/apartment_team.yaml (lists are replaced by includes, so it is restated here)
team:
  - name: a1
    plugin: a1          # sim in the live mission
    model:
      kind: a1
      footprint_radius: 0.3
      max_linear_speed: 0.5
      max_angular_speed: 1.2
      lidar: {fov: 270, beams: 541, range_max: 10.0, rate: 10.0, costmap_half_width: 4.0, costmap_forward: 4.0}
      camera: {hfov: 69, max_range: 4.0, rate: 5.0}
  - name: hsr
    plugin: sim
    model:
      kind: hsr
      footprint_radius: 0.25
      max_linear_speed: 0.3
      max_angular_speed: 1.0
      lidar: {fov: 270, beams: 1081, range_max: 20.0, rate: 10.0, costmap_half_width: 4.0, costmap_forward: 4.0}
      camera: {hfov: 58, max_range: 4.0, rate: 5.0}
