guidance:
  ros__parameters:
    use_sim_time: true
    profile_file: reference       # a shipped profile name or a CSV path
    graph_roles: [plant, guidance, controller]   # add recorder to wait for one
    startup_timeout_s: 30.0
    plant_timeout_s: 15.0
