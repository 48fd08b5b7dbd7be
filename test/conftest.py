"""Test environment, set before any test module imports rclpy.

DDS discovery stays on this machine (the default multicasts onto the network), the RMW is the
one the wheels ship, ROS logs go to a temporary folder, the message interfaces are found in
the venv, and rclpy checks message field types. The Makefile exports the same; these defaults
make a plain `pytest` equally safe.

Fast DDS keeps to its UDPv4 transport here, not its shared-memory one: the suite starts and
kills hundreds of ROS processes, a killed one leaves its segments in /dev/shm, and in two
fresh-clone runs on 2026-12-16 a later player and the display's node then hung at exit (the
tests' 10-15 s limits; both pass alone). On UDPv4 the same suite passed with no process left.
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
    ("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4"),
):
    os.environ.setdefault(_name, _value)
