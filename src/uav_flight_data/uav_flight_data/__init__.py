"""Flight data: record the stack into rosbag2 (MCAP) bags and analyse them (see docs/recording.md)."""
