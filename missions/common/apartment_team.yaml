# yaml-language-server: $schema=../mission.schema.json
# Shared by the shipped missions: the apartment world, the paper's two-robot team, the tree, how to run.
# The missions that include this file set only the planner and LIVE settings.
world: ../apartment/world.yaml
tree: ../trees/search.yaml

team:
  # Unitree A1 quadruped: carrot planner, lidar, RealSense D435 colour camera (~69 deg)
  - name: a1
    plugin: sim
    model:
      kind: a1
      footprint_radius: 0.3
      max_linear_speed: 0.5
      max_angular_speed: 1.2
      lidar: {fov: 270, beams: 541, range_max: 10.0, rate: 10.0, costmap_half_width: 4.0, costmap_forward: 4.0}
      camera: {hfov: 69, max_range: 4.0, rate: 5.0}
  # Toyota HSR: omnidirectional base, Hokuyo UST-20LX (270 deg, 1081 beams, 20 m), head RGB-D (~58 deg)
  - name: hsr
    plugin: sim
    model:
      kind: hsr
      footprint_radius: 0.25
      max_linear_speed: 0.3
      max_angular_speed: 1.0
      lidar: {fov: 270, beams: 1081, range_max: 20.0, rate: 10.0, costmap_half_width: 4.0, costmap_forward: 4.0}
      camera: {hfov: 58, max_range: 4.0, rate: 5.0}

server:
  heartbeat_timeout: 5.0
  grid_resolution: 0.1

run:
  time_limit: 900
  tick_rate: 10
  perception_rate: 5
