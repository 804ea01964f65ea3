"""ROS 2 without ROS: the MCAP recording of a run, its topics, frames and CDR encoding."""
