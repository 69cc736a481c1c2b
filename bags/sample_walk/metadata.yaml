rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 2950000000
  files:
  - duration:
      nanoseconds: 2950000000
    message_count: 120
    path: sample_walk.mcap
    starting_time:
      nanoseconds_since_epoch: 1765584000000000000
  message_count: 120
  relative_file_paths:
  - sample_walk.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1765584000000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 60
    topic_metadata:
      name: /joint_states
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: 
        RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  - message_count: 60
    topic_metadata:
      name: /tf
      offered_qos_profiles: []
      serialization_format: cdr
      type: tf2_msgs/msg/TFMessage
      type_description_hash: 
        RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087
  version: 9
