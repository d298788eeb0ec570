"""rosbag2-compatible bags (storage mcap, metadata version 9): writer, reader, the controller's log,
sit-record, sit-replay, sit-bag-repair, sit-plot. See docs/logging.md."""
