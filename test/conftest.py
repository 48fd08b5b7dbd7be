"""Test environment, set before any test module imports rclpy.

DDS discovery stays on this machine (the default multicasts onto the network), the RMW is the
one the wheels ship, ROS logs go to a temporary folder, the message interfaces are found in
the venv, and rclpy checks message field types. The Makefile exports the same; these defaults
make a plain `pytest` equally safe.

SIGINT is given back its default handler when the suite was started with it ignored (as a shell
does for a job started with `&` without job control): the tests stop nodes, players and the
display with SIGINT, and a child process inherits an ignored signal.
"""

import os
import signal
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

if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
