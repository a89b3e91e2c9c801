"""rosbag2-compatible MCAP: writing sessions, reading bags (whole, split or torn), replay."""
