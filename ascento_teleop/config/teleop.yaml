# Joystick teleop (ascento_teleop). Every key is typed and checked at startup
# (ascento_teleop.mapping.TeleopConfig); a bad value fails naming the key.
# Default button/axis indices: the Linux joystick API's Xbox-pad order
# (A=0 B=1 X=2 Y=3 LB=4 RB=5 BACK=6 START=7; left stick axes 0/1, right stick 3/4).
teleop:
  device_path: /dev/input/js0
  device_format: js
  num_axes: 8
  num_buttons: 11
  publish_rate_hz: 20.0
  reconnect_period_s: 1.0
  forward_axis: {index: 1, invert: true}
  lateral_axis: {index: 0, invert: true}
  yaw_axis: {index: 3, invert: true}
  deadzone: 0.08
  max_goal_distance_m: 1.0
  max_heading_error_rad: 0.8
  height_step_m: 0.02
  initial_height_m: 0.0
  deadman_button: 4
  stair_mode_button: 2
  estop_button: 1
  start_button: 7
  stop_button: 6
  height_up_button: 3
  height_down_button: 0
