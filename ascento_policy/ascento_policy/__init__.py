"""The policy node: runs an exported actor at the contract's rate behind a safety state machine.

Pure core (no rclpy): ``settings`` (config schema), ``model`` (loading + startup checks),
``observation`` (messages-free inputs -> the contract's vector), ``actions`` (decode + clamp),
``safety`` (state machine), ``loop_timing`` (absolute deadlines, counters, percentiles),
``controller`` (one tick: the above glued together). ``node`` is the thin ROS 2 wrapper.
"""
