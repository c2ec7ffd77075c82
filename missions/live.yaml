# yaml-language-server: $schema=mission.schema.json
# The paper's method "Lidar CPP + LIVE": lidar coverage plans, inspection regions from unmapped lidar
# points (STFs), and at most one priority waypoint per robot every min_priority_interval seconds.
name: live
description: Lidar CPP + LIVE on the apartment (the paper's method; the default mission)
include: [common/apartment_team.yaml]
planner: {setting: lidar_cpp}
live:
  enabled: true
  min_priority_interval: 20.0
