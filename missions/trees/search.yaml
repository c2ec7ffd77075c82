# yaml-language-server: $schema=../tree.schema.json
# The one behavior tree of the shipped missions (lidar_cpp, visual_cpp, live, live_realloc).
# Each robot runs its own copy. Until every target is found: while healthy, follow the global coverage
# plan, preempted by inspection of a priority waypoint when the waypoint manager holds one (LIVE on);
# a failed navigation runs a recovery (back up / wait / replan, in turn) and retries; a waypoint that
# still fails is passed over; 3 recoveries without reaching any waypoint, or a robot that fails for
# good (bumped, fell, lost), and it reports the failure to the server and drops out.
root:
  Selector:
    name: Mission
    children:
      - AllTargetsFound
      - Sequence:
          name: Search
          memory: false
          children:
            - RobotHealthy
            - Recovery:
                name: RecoverNavigation
                number_of_retries: 3
                reset_on_progress: true        # Nav2 counts per goal: a reached waypoint starts afresh
                children:
                  - Preempt:
                      name: InspectOrCover
                      children:
                        - Subtree: {tree: Inspect}
                        - FollowCoverage:
                            skip_after_failures: 2   # one recovery per waypoint, then pass it over
                  - Subtree: {tree: Recoveries}
      - ReportFailure

subtrees:
  # LIVE: visit the priority waypoint of an inspection region and look from it for 1 s (five frames of the
  # 5 Hz cameras held still), giving up after 90 s of mission time
  Inspect:
    Sequence:
      name: Inspection
      memory: false
      children:
        - RegionAvailable
        - Timeout:
            duration: 90
            child:
              InspectRegion: {look: 1.0}

  # Nav2-style round-robin recoveries: each failure tries the next one
  Recoveries:
    RoundRobin:
      name: Recoveries
      children:
        - BackUp: {distance: 0.3}
        - Wait: {duration: 2.0}
        - RequestReplan
