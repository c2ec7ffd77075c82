# yaml-language-server: $schema=mission.schema.json
# The paper's baseline "Lidar CPP": coverage planned for the wide lidar footprint, no LIVE.
name: lidar_cpp
description: Lidar CPP on the apartment (paper baseline)
include: [common/apartment_team.yaml]
planner: {setting: lidar_cpp}
live: {enabled: false}
