"""Map formats: AMRL vector maps, ROS map_server occupancy maps, and conversions between them."""
