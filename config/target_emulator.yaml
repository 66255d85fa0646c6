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
                                 # correlated_walk | patrol | evader (flees chaser/cmd_pose)
    bounds: [-50.0, -50.0, 50.0, 50.0]   # xmin, ymin, xmax, ymax, m
    waypoints: [0.0, 0.0]        # waypoints and patrol motions: x0, y0, x1, y1, ...
    map_file: ''                 # GeoJSON obstacle map the target avoids
    stop_on_capture: true        # stand still while chase/status is CAPTURED
