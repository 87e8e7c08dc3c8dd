recorder:
  ros__parameters:
    use_sim_time: true
    output_dir: ''                # bag directory to create; '' = rlv_<UTC timestamp> here
    compression: none             # none (rosbag2's default) | zstd | lz4
    chunk_size_bytes: 786432      # rosbag2's mcap default, 768 KiB
    ack_every_steps: 10
    poll_period_s: 0.01           # wall time between reads of the recorded topics (batches)
    extra_topics: ''              # comma-separated glob patterns of more topics to record
    finish_timeout_s: 10.0
    graph_roles: [plant, guidance, controller]
    startup_timeout_s: 30.0
    plant_timeout_s: 15.0
