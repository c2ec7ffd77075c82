# yaml-language-server: $schema=mission.schema.json
# A short variant of `live` for tests and CI: the same mission with a 3-minute time limit.
name: live_short
description: live with a short time limit (tests / CI)
include: [live.yaml]
run: {time_limit: 180}
