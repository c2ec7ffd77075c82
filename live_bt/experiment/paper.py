"""The paper's published figures (LaTeX source in ../shared/seed), for the side-by-side report.

Table I is given numerically. Fig. 4 and the difficulty results are images in the paper; what its text
states is kept here and the per-object rates are derived from it: 30 objects per setting (15 trials x
2), 9 easy, 12 medium, 9 hard; "easy found nearly 100%"; Lidar CPP medium+hard 14.3% (3 of 21); LIVE
medium 100%, hard 67%; Visual CPP medium 67%, hard 44%. Hence objects found: Lidar CPP (9+3)/30 = 40%,
Visual CPP (9+8+4)/30 = 70%, LIVE (9+12+6)/30 = 90%, matching the stated +20% and +50% boosts.
"""

from __future__ import annotations

# Table I: average path length (m) per robot and overall, per initial condition; "all" is the last row.
TABLE_I = {
    "visual_cpp": {"IC1": {"hsr": 36.9, "a1": 46.5, "overall": 41.7},
                   "IC2": {"hsr": 15.0, "a1": 32.2, "overall": 23.6},
                   "IC3": {"hsr": 30.2, "a1": 44.1, "overall": 37.2},
                   "all": {"hsr": 27.4, "a1": 40.9, "overall": 34.2}},
    "live": {"IC1": {"hsr": 19.4, "a1": 32.9, "overall": 26.1},
             "IC2": {"hsr": 17.0, "a1": 22.5, "overall": 19.7},
             "IC3": {"hsr": 25.2, "a1": 46.0, "overall": 35.6},
             "all": {"hsr": 20.5, "a1": 33.8, "overall": 27.2}},
}

# share of the 30 objects found per setting (derived, see module doc)
OBJECTS_FOUND = {"lidar_cpp": 12 / 30, "visual_cpp": 21 / 30, "live": 27 / 30}

# objects found by difficulty (easy stated as "nearly 100%"; Lidar CPP gives only medium+hard combined)
BY_DIFFICULTY = {
    "lidar_cpp": {"easy": 1.0, "medium+hard": 3 / 21},
    "visual_cpp": {"easy": 1.0, "medium": 8 / 12, "hard": 4 / 9},
    "live": {"easy": 1.0, "medium": 12 / 12, "hard": 6 / 9},
}

# failure shares the text states (of the 30 objects / 15 trials, as the paper words them)
STATED_FAILURES = {
    "lidar_cpp": {"Path Failure": 0.40},
    "visual_cpp": {"HSR Navigation Failure": 0.167},
}

TRIALS_PER_SETTING = 15
SETTING_LABELS = {"lidar_cpp": "Lidar CPP", "visual_cpp": "Heuristic Visual CPP", "live": "Lidar CPP + LIVE",
                  "live_realloc": "LIVE + reallocation (beyond the paper)"}
