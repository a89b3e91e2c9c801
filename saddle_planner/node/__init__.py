"""The ROS 2 side: the managed planner node, its parameters and the small tools around it."""
