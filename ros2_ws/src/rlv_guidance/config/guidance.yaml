guidance:
  ros__parameters:
    use_sim_time: true
    profile_file: reference       # a shipped profile name or a CSV path
    command_lead_steps: 2         # commands sent ahead of the state (0: answer each step)
    control_rate_hz: 100.0        # the plant's rate: the stamps of the commands sent ahead
    duration_s: 20.0              # the plant's run length: nothing is sent ahead past its end
    graph_roles: [plant, guidance, controller]   # add recorder to wait for one
    startup_timeout_s: 30.0
    plant_timeout_s: 15.0
