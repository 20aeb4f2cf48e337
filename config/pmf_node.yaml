# Parameters of pmf_node (ROS 2 parameters file layout). Every parameter is
# declared as a ROS parameter (list/get/set with `ros2 param` or rclpy);
# values are validated at start-up and on every set. `pmf_node
# --params-table` prints this table with types and ranges.
/**:
  ros__parameters:
    # string: task (YAML, CLI format) made active at start-up; "" = none.
    task_file: "config/tasks/painting.yaml"
    # string: frame id of the task (world) frame in published headers.
    frame_id: "world"
    # string: geometry_msgs/PoseStamped of the master device (master base frame).
    master_pose_topic: "master_pose"
    # string: expected header.frame_id of master poses (others dropped and counted); "" = any.
    master_frame_id: ""
    # string: geometry_msgs/PoseStamped of fixed objects; header.frame_id = object id.
    fixed_pose_topic: "fixed_object_poses"
    # string: geometry_msgs/PoseStamped, projected target pose of the slave tool.
    target_pose_topic: "target_pose"
    # string: geometry_msgs/WrenchStamped, guidance wrench in the master frame.
    wrench_topic: "guidance_wrench"
    # string: pmf_msgs/GuidanceStatus.
    status_topic: "guidance_status"
    # string: visualization_msgs/MarkerArray of the active subspace (reserved).
    marker_topic: "subspace_markers"
    # string: std_msgs/Bool clutch (operator present); start-up only.
    operator_present_topic: "operator_present"
    # double, Hz, [1, 10000], start-up only: guidance loop rate.
    loop_rate_hz: 1000.0
    # double, Hz, [0.1, 1000], start-up only: guidance_status rate.
    status_rate_hz: 20.0
    # double, s, [0.01, 60], start-up only: /diagnostics period (diagnostic_updater's 1 s).
    diagnostics_period_s: 1.0
    # double, s, [0.001, 10]: master pose older than this is stale.
    master_timeout_s: 0.1
    # double, s, [0, 10]: ramp-down time of the wrench once stale.
    watchdog_ramp_s: 0.2
    # double, s, [0, 10]: the wrench blends to the new pull over this at every engagement.
    engage_ramp_s: 0.3
    # double, Hz, [0, 1000]: low-pass cut-off of the error rate (0: none).
    rate_cutoff_hz: 30.0
    # double, rad, [0, 3.15]: clutch re-engagement gate (0: re-index the whole pose).
    alignment_gate_rad: 0.0
    # double, J, [0, 1000]: energy tank capacity (0: no tank).
    tank_capacity_j: 5.0
    # double, W, [0, 1e4]: most power the fixture may inject.
    tank_power_limit_w: 10.0
    # double, N·s/m, [0, 1e4]: the device's own damping (0: unknown, no stiffness cap).
    device_damping: 0.0
    # double, m/s, [0, 100]: largest speed of the published target (0: no
    # limit); it moves toward the projected target along the subspace.
    target_max_linear_speed: 0.25
    # double, rad/s, [0, 1000]: largest angular speed of the target (0: no limit).
    target_max_angular_speed: 0.8
    # double, m/s², [0, 1e4]: largest acceleration of the target (0: no limit).
    target_max_linear_accel: 1.0
    # double, rad/s², [0, 1e5]: largest angular acceleration (0: no limit; FR3 joints: 10).
    target_max_angular_accel: 2.0
    # double, m/s³, [0, 1e6]: largest jerk of the target (0: no limit; FR3: 4500).
    target_max_linear_jerk: 500.0
    # double, rad/s³, [0, 1e7]: largest angular jerk (0: no limit; FR3: 8500, joints 5000).
    target_max_angular_jerk: 1000.0
    # double, m, [0, 10]: a new subspace (task, branch, re-solve) this near the
    # target is joined within the limits; farther, the target stops until the
    # operator re-engages (clutch or enable).
    join_distance_m: 0.02
    # double, rad, [0, 3.15]: the same, rotational distance.
    join_angle_rad: 0.1
    # double, N/m, [0, 1e5]: translational stiffness toward the subspace.
    stiffness_linear: 200.0
    # double, N·m/rad, [0, 1e3]: rotational stiffness.
    stiffness_angular: 2.0
    # double, N·s/m, [0, 1e4]: translational damping (on the error rate).
    damping_linear: 5.0
    # double, N·m·s/rad, [0, 100]: rotational damping.
    damping_angular: 0.05
    # double, N, [0, 1000]: force saturation.
    max_force: 10.0
    # double, N·m, [0, 100]: torque saturation.
    max_torque: 1.0
    # double, [1e-3, 1e3]: master-to-task motion scale.
    motion_scale: 1.0
    # double[7], m and quaternion x y z w: master base frame in the task frame.
    master_to_task: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
    # double[7], m and quaternion x y z w: mobile object frame in the tool frame (grasp).
    tool_to_mobile: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
    # bool, start-up only: the master pose subscription best effort depth 5
    # (false: reliable depth 100); target and wrench are always published
    # reliable without blocking.
    sensor_data_qos: true
    # bool: stamps from /clock (rosgraph_msgs/Clock) instead of the wall clock.
    use_sim_time: false
    # bool: guidance enabled at start-up (also the enable_guidance service).
    guidance_enabled: true
    # string array, "object=frame" entries: fixed objects placed from TF
    # (/tf, /tf_static chains to frame_id); the task re-solves when they move.
    fixed_object_frames: []
    # string, start-up only: how services pair replies with requests,
    # "enhanced" (rmw_fastrtps clients) or "cyclone" (rmw_cyclonedds clients).
    service_mapping: "enhanced"
    # string, start-up only: the transport, "dds", "zenoh" (rmw_zenoh's
    # protocol; ZENOH_SESSION_CONFIG_URI / ZENOH_CONFIG_OVERRIDE apply) or
    # "auto" (zenoh when RMW_IMPLEMENTATION=rmw_zenoh_cpp).
    middleware: "auto"
    # string, start-up only: the target broadcast on /tf as this frame ("" = off).
    target_frame_id: "pmf_target"
    # integer, [1, 1000], start-up only: broadcast every Nth target (10 at 1 kHz = 100 Hz).
    target_frame_decimation: 10
    # integer, bytes, [65536, 1e9], start-up only: a larger incoming message
    # or request is refused before it is assembled (nothing of it held).
    max_incoming_message_bytes: 1048576
