# yaml-language-server: $schema=../tree.schema.json
# The subtrees the shipped trees share (search.yaml, search_realloc.yaml).
subtrees:
  # LIVE: visit the priority waypoint of an inspection region and look from it for 1 s (five frames of the
  # 5 Hz cameras held still), giving up after 90 s of mission time (a failed attempt; a visit halted by a yield
  # or a branch of higher priority is none)
  Inspect:
    Sequence:
      name: Inspection
      memory: false
      children:
        - RegionAvailable
        - InspectRegion: {look: 1.0, timeout: 90}

  # a second look at an unconfirmed object track (a detection the team could not yet confirm), from a viewpoint
  # the server picks and claims for this robot, held until the tracks' test decides it, at most 10 s: the
  # test's mean frames to confirm an object from its first hit, about 19 at P_D 0.38 (3.25 m) and 50 at 0.16
  # (3.75 m, the farthest a viewpoint stands): 50 frames of the 5 Hz cameras; given up after 90 s (a track
  # still undecided is offered again, up to the server's verify_claims)
  Verify:
    VerifyTrack: {look: 10.0, timeout: 90}

  # what preempts coverage: an inspection region first, else an unconfirmed track
  LookAgain:
    Selector:
      name: LookAgain
      children:
        - Subtree: {tree: Inspect}
        - Subtree: {tree: Verify}

  # Nav2-style round-robin recoveries: each failure tries the next one
  Recoveries:
    RoundRobin:
      name: Recoveries
      children:
        - BackUp: {distance: 0.3}
        - Wait: {duration: 2.0}
        - RequestReplan
