# yaml-language-server: $schema=../tree.schema.json
# The tree of live_realloc (beyond the paper): search.yaml's, and when a robot's coverage is done while objects
# are missing, it goes on to the team's open inspection regions and unconfirmed tracks (claimed through the
# server, InspectRemaining) instead of sitting idle; with none on offer it waits for those a teammate still on
# the move opens, and ends once the team has stood still 10 s (or at the time limit); a plan the server
# reallocates to it meanwhile is covered next.
include: [subtrees.yaml]
root:
  Selector:
    name: Mission
    children:
      - ObjectsConfirmed
      - Sequence:
          name: Search
          memory: false
          children:
            - RobotHealthy
            - Recovery:
                name: RecoverNavigation
                number_of_retries: 3
                reset_on_progress: true
                children:
                  - GiveWay:                   # as in search.yaml
                      child:
                        Sequence:
                          name: CoverThenRemaining
                          memory: true
                          children:
                            - Preempt:
                                name: InspectOrCover
                                children:
                                  - Subtree: {tree: LookAgain}
                                  - FollowCoverage:
                                      skip_after_failures: 2
                            - InspectRemaining: {look: 1.0, track_look: 10.0}
                            - Preempt:                 # a plan reallocated while it waited (else done at once)
                                name: InspectOrCoverAgain
                                children:
                                  - Subtree: {tree: LookAgain}
                                  - FollowCoverage:
                                      skip_after_failures: 2
                  - Subtree: {tree: Recoveries}
      - ReportFailure
