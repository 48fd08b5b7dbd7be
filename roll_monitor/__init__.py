"""roll_monitor: ship roll monitoring (T0, damping, GM, resonance risk and advice).

The engine (everything but the node adapter `node`, `node_params`, `ros_convert`, `bag`'s writer
and `cli.play`) imports no rclpy.
"""

__version__ = "0.1.0"
