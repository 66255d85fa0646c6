# Parameters of the chase_planner target_emulator node (docs/design.md section 5.3).
# Use: ros2 run chase_planner target_emulator --ros-args --params-file config/target_emulator.yaml
#      (from the venv: target_emulator --ros-args --params-file config/target_emulator.yaml)
# In this file (and with -p) an integer is read as a double (max_speed: 1 is 1.0), and an
# all-integer array as doubles (bounds: [-50, -50, 50, 50]); one array must not mix integers
# and decimals ([-50, -50.0, 50, 50] does not parse). A change at run time (ros2 param set)
# needs the decimal point (1.0), or it is refused.
/**:
  ros__parameters:
    max_speed: 0.5               # m/s; maximum step per tick a = max_speed / rate
    rate: 10.0                   # Hz
    seed: 0
    # start_x, start_y and bounds given here win over a map's scenario member; delete them
    # to take the scenario's target start and bounds (docs/design.md section 5.3)
    start_x: 10.0                # m
    start_y: 5.0                 # m
    frame_id: map
    motion: random_walk          # random_walk | static | waypoints | constant_velocity |
                                 # correlated_walk | patrol | evader (flees chaser/cmd_pose) |
                                 # track (replays track_file)
    bounds: [-50.0, -50.0, 50.0, 50.0]   # xmin, ymin, xmax, ymax, m
    waypoints: [0.0, 0.0]        # waypoints and patrol motions: x0, y0, x1, y1, ...
    map_file: ''                 # GeoJSON obstacle map the target avoids
    stop_on_capture: true        # stand still while chase/status is CAPTURED
    # the Earth (docs/design.md section 11); .nan: unset (a geographic map's centre)
    datum_latitude: .nan         # deg
    datum_longitude: .nan        # deg
    map_crs: ''                  # CRS of a map_file without a crs member ('': metres)
    output: pose                 # pose | fix (target/fix, needs a datum) | both
    gps_noise: 0.0               # m, 1-sigma per horizontal axis of target/fix
    gps_status: 0                # status.status of target/fix (0: STATUS_FIX)
    # a recorded track as the target (docs/design.md section 19), with motion: track
    track_file: ''               # GPX, CSV, GeoJSON or a bag, e.g. config/tracks/cerknica_walk.gpx
    track_time_scale: 1.0        # recorded seconds per second
    track_start_offset: 0.0      # s into the track
    track_end: hold              # hold | loop
