"""The installed `roll_monitor_node` as a process over real DDS on localhost, and the files it
starts from: the params file, the launch file, the console script's refusals and --help."""

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.executors import SingleThreadedExecutor
from test_node import CONFIG, DOMAIN, ROOT, statuses

from roll_monitor.core import config as params
from roll_monitor.ros.node_config import ALL_SPECS, NODE_SPECS


def test_params_file_holds_every_parameter_with_its_default():
    """config/roll_monitor.yaml names every parameter the node declares (the engine components'
    and the node's own), each at its default: the table is derived, nothing registers on import."""
    tree = yaml.safe_load(CONFIG.read_text())[params.ANY_NODE]["ros__parameters"]
    assert sorted(params.flatten(tree)) == sorted(ALL_SPECS), set(params.flatten(tree)) ^ set(ALL_SPECS)
    engine, node = params.load_file(CONFIG, NODE_SPECS)
    assert engine == params.defaults()
    assert node == {name: spec.default for name, spec in NODE_SPECS.items()}


def test_launch_file_byte_compiles(tmp_path):
    import py_compile

    py_compile.compile(str(ROOT / "launch" / "roll_monitor.launch.py"), cfile=str(tmp_path / "l.pyc"), doraise=True)


def run_node(*args, domain):
    """roll_monitor_node with `--ros-args ARGS` (none: no --ros-args at all) on its own DDS domain."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    executable = Path(sys.executable).with_name("roll_monitor_node")
    return subprocess.Popen(
        [str(executable), *(["--ros-args", *args] if args else [])],
        env=env,
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def test_console_script_publishes_diagnostics_and_exits_cleanly_on_sigint():
    domain = DOMAIN + 1
    process = run_node("--params-file", str(CONFIG), domain=domain)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    try:
        probe = rclpy.create_node("roll_monitor_probe_cli", context=context)
        received = []
        probe.create_subscription(DiagnosticArray, "/diagnostics", received.append, 10)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(probe)
        deadline = time.monotonic() + 20.0

        def inputs_level():
            return received and statuses(received[-1])["roll_monitor: inputs"][0]

        while inputs_level() != DiagnosticStatus.ERROR[0] and time.monotonic() < deadline and process.poll() is None:
            executor.spin_once(timeout_sec=0.1)
        assert received, f"no /diagnostics; node exit {process.poll()}"
        status = statuses(received[-1])
        assert "roll_monitor: stability" in status
        assert status["roll_monitor: inputs"][1].startswith("no IMU data since start"), status  # > imu_timeout_s
        assert all(s.hardware_id for s in received[-1].status)
    finally:
        process.send_signal(signal.SIGINT)
        out, err = process.communicate(timeout=15)
        rclpy.try_shutdown(context=context)
    assert process.returncode == 0, err
    assert "Traceback" not in err and not re.search(r"\]: _on_\w+: ", err), err  # no callback failed
    assert "inputs: no IMU data since start" in err  # the level changes are logged


def test_console_script_refuses_a_bad_params_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("roll_monitor:\n  ros__parameters:\n    ship:\n      beam_m: -1.0\n")
    process = run_node("--params-file", str(bad), domain=DOMAIN + 1)
    out, err = process.communicate(timeout=20)
    assert process.returncode == 2 and "ship.beam_m" in out + err, (process.returncode, out, err)


def test_console_script_refuses_a_missing_params_file_and_explains_itself_with_help(tmp_path):
    process = run_node("--params-file", str(tmp_path / "missing.yaml"), domain=DOMAIN + 1)
    out, err = process.communicate(timeout=20)
    assert process.returncode == 2 and "cannot start" in err and "missing.yaml" in err, (process.returncode, out, err)
    executable = Path(sys.executable).with_name("roll_monitor_node")
    shown = subprocess.run([str(executable), "--help"], capture_output=True, text=True, timeout=20)
    assert shown.returncode == 0 and "--params-file" in shown.stdout and "imu/data" in shown.stdout


def test_the_params_file_applies_in_a_namespace(tmp_path):
    """`/**:` in config/roll_monitor.yaml: a node started in a namespace still gets its
    particulars; an integer for a decimal parameter (beam_m: 32) is read as analyze reads it."""
    ship = tmp_path / "ship.yaml"
    ship.write_text(CONFIG.read_text().replace("beam_m: 0.0", "beam_m: 32", 1))
    assert params.load_yaml(ship)["ship.beam_m"] == 32.0
    process = run_node("-r", "__ns:=/ship1", "--params-file", str(ship), domain=DOMAIN + 2)
    try:
        deadline = time.monotonic() + 20
        lines = []
        while time.monotonic() < deadline:
            line = process.stderr.readline()
            lines.append(line)
            if "inputs:" in line:
                break
        assert "/ship1/imu/data" in lines[-1] and "beam_m 32" in lines[-1], lines
    finally:
        process.send_signal(signal.SIGINT)
        process.communicate(timeout=20)


def test_console_script_without_a_params_file_says_it_runs_on_defaults():
    """No params file: the start-up log says so and that ship.beam_m is 0; /diagnostics' stability
    says both."""
    domain = DOMAIN + 3
    process = run_node(domain=domain)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    try:
        probe = rclpy.create_node("roll_monitor_probe_defaults", context=context)
        received = []
        probe.create_subscription(DiagnosticArray, "/diagnostics", received.append, 10)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(probe)
        deadline = time.monotonic() + 20.0
        while not received and time.monotonic() < deadline and process.poll() is None:
            executor.spin_once(timeout_sec=0.1)
        assert received, f"no /diagnostics; node exit {process.poll()}"
        status = statuses(received[-1])
        level, message, values = status["roll_monitor: stability"]
        # STALE: no IMU sample has been used (docs/timebase.md); the warnings stand in its message
        assert level in (DiagnosticStatus.WARN[0], DiagnosticStatus.STALE[0]) and "ship.beam_m is 0" in message, message
        assert "no parameters given" in message, message
    finally:
        process.send_signal(signal.SIGINT)
        out, err = process.communicate(timeout=15)
        rclpy.try_shutdown(context=context)
    assert process.returncode == 0, err
    assert "no parameters given (no --ros-args --params-file FILE)" in err, err
    assert "ship.beam_m is 0 (unknown): no GM possible" in err, err


@pytest.mark.parametrize(
    "args",
    [
        ["--params-file", "config/roll_monitor.yaml"],
        ["--ros-args", "-p", "ship.beam_m:=20.0", "--", "--params-file=x.yaml"],
    ],
)
def test_console_script_refuses_a_params_file_outside_ros_args(args):
    """rclpy ignores --params-file outside --ros-args: the node would run on the defaults. Exit 2, saying why."""
    executable = Path(sys.executable).with_name("roll_monitor_node")
    shown = subprocess.run(
        [str(executable), *args],
        capture_output=True,
        text=True,
        timeout=20,
        cwd=ROOT,
        env=dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN + 4)),
    )
    assert shown.returncode == 2, (shown.stdout, shown.stderr)
    assert "outside --ros-args would be ignored" in shown.stderr and "--ros-args --params-file FILE" in shown.stderr
