# Parameters of the chase_planner target_emulator node (docs/design.md section 5.3).
# Use: ros2 run chase_planner target_emulator --ros-args --params-file config/target_emulator.yaml
# Doubles must be written with a decimal point (1.0, not 1).
/**:
  ros__parameters:
    max_speed: 0.5               # m/s; maximum step per tick a = max_speed / rate
    rate: 10.0                   # Hz
    seed: 0
    start_x: 10.0                # m
    start_y: 5.0                 # m
    frame_id: map
    motion: random_walk          # random_walk | static | waypoints
    bounds: [-50.0, -50.0, 50.0, 50.0]   # xmin, ymin, xmax, ymax, m
    waypoints: [0.0, 0.0]        # waypoints motion: x0, y0, x1, y1, ...
    map_file: ''                 # GeoJSON obstacle map the target avoids
    stop_on_capture: true        # stand still while chase/status is CAPTURED
