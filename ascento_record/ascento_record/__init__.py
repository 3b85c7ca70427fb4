"""Recording (rosbag2, MCAP) and replay of Ascento runs. ``bag`` is the ROS-free core."""
