# Parameters of the chase_planner planner node (docs/design.md section 5.3).
# Use: ros2 run chase_planner planner --ros-args --params-file config/planner.yaml
#      (from the venv: planner --ros-args --params-file config/planner.yaml)
# In this file (and with -p) an integer is read as a double (chaser_speed: 1 is 1.0);
# a change at run time (ros2 param set) needs the decimal point (1.0), or it is refused.
/**:
  ros__parameters:
    method: shortest_leap        # shortest_leap | iterative_recovery | bug0 | bug1 | bug2 | visibility | dstar_lite
    chaser_speed: 1.0            # m/s; step per tick h = chaser_speed / tick_rate
    tick_rate: 10.0              # Hz
    capture_radius: 0.3          # m
    pendulum_threshold: 5        # direction flips before Shortest Leap locks (0: never)
    robot_radius: 0.0            # m, obstacles are inflated by it
    target_timeout: 1.0          # s, an older target is lost (TARGET_LOST)
    frame_id: map
    reachability_guard: true     # false: the paper's behaviour
    pose_feedback: false         # true: plan from chaser/pose
    # start_x and start_y given here win over a map's scenario member; delete them to start
    # at the scenario's chaser position (docs/design.md section 5.3)
    start_x: 0.0                 # m
    start_y: 0.0                 # m
    map_file: ''                 # GeoJSON obstacle map ('' : obstacles topic only)
    grid_resolution: 0.25        # m, cell size of grid-based methods (dstar_lite)
    # the Earth (docs/design.md section 11); .nan: unset (a geographic map's centre, else the
    # first valid fix)
    datum_latitude: .nan         # deg
    datum_longitude: .nan        # deg
    map_crs: ''                  # CRS of a map_file without a crs member ('': metres)
    target_source: pose          # pose (target/pose) | fix (target/fix, NavSatFix)
    # interception and the target filter (docs/design.md section 13)
    intercept: none              # none: aim at the sensed target (the paper) | lead: intercept
    intercept_horizon: 10.0      # s, the furthest time ahead lead predicts
    measurement_noise: 0.1       # m, standard deviation of a target pose
    process_noise: 1.0           # m/s^2, the target's white acceleration
    gate: 13.8                   # chi-square (2 dof) gate of the target filter
    # before the map (docs/design.md section 17): hold (WAITING_FOR_MAP) until the obstacles
    # topic has given a set and it is built; the default is true with map_file '', else false
    wait_for_obstacles: true
    obstacles_timeout: 0.0       # s, then plan with what there is (0: wait for ever)
    # the body and cmd_vel (docs/design.md section 18); chaser_speed is the largest speed
    kinematics: holonomic        # holonomic | diff_drive | ackermann
    max_angular_speed: 2.0       # rad/s
    max_linear_accel: 2.5        # m/s^2
    max_angular_accel: 3.2       # rad/s^2
    wheelbase: 0.5               # m, ackermann
    max_steering_angle: 0.6      # rad, ackermann
    allow_reverse: true          # ackermann may drive backwards (section 18.6)
    control_horizon: 0.5         # s, checked beyond the tick (at least the braking distance)
    lookahead_time: 1.0          # s, lookahead = speed * lookahead_time along the path
    rotate_to_heading_angle: 0.785  # rad, diff_drive turns on the spot beyond it
    track_margin: 0.1            # m, the plan keeps this far from the inflated obstacles
    cmd_vel_stamped: true        # false: cmd_vel is a plain Twist
    odom_feedback: false         # true: the chaser's pose comes from odom
    odom_origin: [0.0, 0.0, 0.0]  # the odom frame's pose in frame_id [x, y, yaw]
    odom_timeout: 0.5            # s, older odometry stops the body
    odom_frame: odom             # the frame of the odometry (frame_id: already in the map)
    # the laser scanner (docs/design.md section 21): obstacles seen on scan
    scan_obstacles: false        # true: subscribe to scan (sensor_msgs/LaserScan)
    scan_mount: [0.0, 0.0, 0.0]  # the scanner's pose on the robot [x, y, yaw]
    scan_frame: ''               # the frame scans must be in (empty: any)
    scan_window: 20.0            # m, side of the local grid around the chaser
    scan_resolution: 0.1         # m, its cell side
    scan_mark_range: 10.0        # m, hits further away are not marked
    scan_clear_range: 10.0       # m, beams clear at most this far
    scan_target_radius: 0.5      # m, hits this close to the target are not marked
    scan_pose_tolerance: 0.1     # s, the pose placing a scan is at most this far from its stamp
    scan_max_age: 1.0            # s, older scans are dropped
    scan_publish_grid: true      # publish chase/local_grid
