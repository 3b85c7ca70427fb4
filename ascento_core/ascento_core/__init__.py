"""Pure core of ascento-stack: robot model, terrain, observation contract, configuration.

Nothing in this package imports rclpy; nodes in the other packages convert messages and call it.
"""
