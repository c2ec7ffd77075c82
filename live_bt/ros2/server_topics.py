"""The topics between the search server and the robots (names only; both sides import them).

DDS is the distributed layer; every message type is a standard one:

  robot -> server   /<robot>/pose                geometry_msgs/PoseStamped   each localization step (heartbeat)
                    /<robot>/fov                 visualization_msgs/MarkerArray  lidar + camera FoV polygons
                    /<robot>/inspection_regions  visualization_msgs/MarkerArray  the robot's LIVE tracker regions
                    /detections                  visualization_msgs/MarkerArray  "<target> by <robot>" (team-wide)
                    /search_server/request       std_msgs/String (JSON): offer_region, release_region,
                                                 report_failure, request_replan
  server -> robots  /<robot>/global_plan         nav_msgs/Path (latched)     the coverage waypoints
                    /<robot>/priority_waypoint   visualization_msgs/Marker   reply to offer_region (id = seq)
                    /search_map                  nav_msgs/OccupancyGrid (latched, ~1 Hz)
                    /inspection_regions          visualization_msgs/MarkerArray (latched)  team regions
                    /search_server/status        std_msgs/String (JSON, latched): found targets, done,
                                                 failed robots, plan versions, entropy, drop counters

Robots also read their teammates' /<mate>/pose and /<mate>/fov. Marker encodings are in convert.py.
"""

from __future__ import annotations

REQUEST_TOPIC = "/search_server/request"
STATUS_TOPIC = "/search_server/status"
DETECTIONS_TOPIC = "/detections"
SEARCH_MAP_TOPIC = "/search_map"
TEAM_REGIONS_TOPIC = "/inspection_regions"
REQUEST_OPS = ("offer_region", "release_region", "report_failure", "request_replan")


def robot_topic(robot: str, leaf: str) -> str:
    """``/<robot>/<leaf>``: a topic of one robot (pose, fov, inspection_regions, global_plan, ...)."""
    return f"/{robot}/{leaf}"
