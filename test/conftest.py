"""Test environment, set before any test module imports rclpy.

DDS discovery stays on this machine (the default multicasts onto the network), the RMW is the
one the wheels ship, ROS logs go to a temporary folder, the message interfaces are found in
the venv, and rclpy checks message field types. The Makefile exports the same; these defaults
make a plain `pytest` equally safe.
"""

import os
import sys
import tempfile

for _name, _value in (
    ("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST"),
    ("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp"),
    ("AMENT_PREFIX_PATH", sys.prefix),
    ("ROS_LOG_DIR", os.path.join(tempfile.gettempdir(), "roslog")),
    ("ROS_PYTHON_CHECK_FIELDS", "1"),
):
    os.environ.setdefault(_name, _value)
