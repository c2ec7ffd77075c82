# yaml-language-server: $schema=mission.schema.json
# The paper's baseline "Heuristic Visual CPP": coverage planned for the narrow camera footprint, no LIVE.
name: visual_cpp
description: Heuristic Visual CPP on the apartment (paper baseline)
include: [common/apartment_team.yaml]
planner: {setting: visual_cpp}
live: {enabled: false}
