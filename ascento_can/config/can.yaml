# CAN motor stack (ascento_can). Typed and checked at startup against the robot model
# (ascento_can.motor_config): a bad value fails naming the key.
# Bring the buses up outside Python, e.g.:
#   ip link set can0 up type can bitrate 1000000 restart-ms 100 && ip link set can0 txqueuelen 1000
can:
  interface: socketcan
  buses: [can0, can1]
  host_id: 0
  cycle_rate_hz: 200.0
  reply_timeout_s: 0.002
  max_missed_replies: 5
  max_send_errors: 5
  command_timeout_s: 0.1
  stop_cycles: 10
  wheel_position: unwrap
  max_temperature_c: 80
  motors:
    left_hip:    {bus: can0, id: 1, model: AK10-9, direction: 1, zero_offset_rad: 0.0}
    left_knee:   {bus: can0, id: 2, model: AK10-9, direction: 1, zero_offset_rad: 0.0}
    left_wheel:  {bus: can0, id: 3, model: AK80-9, direction: 1, zero_offset_rad: 0.0}
    right_hip:   {bus: can1, id: 4, model: AK10-9, direction: -1, zero_offset_rad: 0.0}
    right_knee:  {bus: can1, id: 5, model: AK10-9, direction: -1, zero_offset_rad: 0.0}
    right_wheel: {bus: can1, id: 6, model: AK80-9, direction: -1, zero_offset_rad: 0.0}
