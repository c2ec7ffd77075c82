"""The coverage planner's settings (the paper's baselines): the names missions, the server and the bench use."""

SETTINGS = ("lidar_cpp", "visual_cpp")  # Lidar CPP, Heuristic Visual CPP
