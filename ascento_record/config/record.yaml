# Recorder (ascento_record). Topic names are relative: they follow the node's namespace.
# Latched topics are subscribed TRANSIENT_LOCAL so a recorder started late still gets them.
record:
  topics:
    imu: sensor_msgs/msg/Imu
    joint_states: sensor_msgs/msg/JointState
    joint_commands: sensor_msgs/msg/JointState
    goal_pose: geometry_msgs/msg/PoseStamped
    stair_mode: std_msgs/msg/Bool
    estop: std_msgs/msg/Bool
    policy/observation: std_msgs/msg/Float32MultiArray
    policy/action: std_msgs/msg/Float32MultiArray
    policy/state: std_msgs/msg/String
    policy/contract_fingerprint: std_msgs/msg/String
    sim_ground_truth/odom: nav_msgs/msg/Odometry
    sim_ground_truth/terrain: std_msgs/msg/String
    /diagnostics: diagnostic_msgs/msg/DiagnosticArray
  latched_topics: [stair_mode, estop, policy/state, policy/contract_fingerprint, sim_ground_truth/terrain]
  # BEST_EFFORT publishers (docs/interfaces.md, QoS profile "sensor")
  sensor_topics: [imu, joint_states, policy/observation, policy/action, sim_ground_truth/odom]
  queue_depth: 50
