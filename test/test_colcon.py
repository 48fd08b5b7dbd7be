"""The colcon route of docs/colcon.md, in a temporary workspace, with colcon from PyPI.

A ROS 2 user puts the repository in a workspace's src/ and runs `colcon build`, `colcon test`
and `source install/setup.bash`. This module does the same (src/roll_monitor is a symlink to
this checkout; the `test` extra installs colcon-common-extensions) and checks what the user
relies on:

- the install holds share/roll_monitor/{package.xml, launch/, config/}, the ament index marker
  and lib/roll_monitor/roll_monitor_node (where `ros2 run` and launch_ros look), and the
  half-cycle detector compiled (with Cython, as pip's build compiles it);
- in the sourced install, ament_index finds the package as `ros2 launch` does
  (get_package_share_directory, get_package_prefix), and `import roll_monitor` is the installed
  copy, not this source tree nor the venv's editable install;
- `colcon test` runs a subset of the package's own tests (COLCON_TEST_ARGS) and they pass,
  against the installed package (PYTHONSAFEPATH=1: colcon starts pytest in the source folder,
  which Python would otherwise put first on sys.path);
- the installed roll_monitor_node, started with the installed params file, publishes
  /diagnostics over real DDS on localhost (private ROS_DOMAIN_ID) and stops on SIGINT, exit 0;
- package.xml declares what the code imports: a rosdep key (exec_depend for the package and the
  launch file, test_depend for the tests), or a pip-only library named in package.xml and
  docs/colcon.md. This one needs no colcon.

Skipped, with a message, where colcon is not installed in this Python; with CI set or
ROLL_MONITOR_REQUIRE_COLCON=1 (`make colcon`) a missing colcon fails instead.
Skipped inside `colcon test` itself (COLCON=1), except the check that needs to be in there.
"""

import ast
import json
import os
import re
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.executors import SingleThreadedExecutor

import roll_monitor

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "roll_monitor"
COLCON_EXE = Path(sys.executable).with_name("colcon")  # the colcon of this Python builds with this Python
DOMAIN = 215 + os.getpid() % 17  # private, and apart from test_node's 10..101
# What `colcon test` runs, a subset that keeps CI short: the bundled bags through analyze against the golden JSON
# (engine, MCAP reader, compression), the node in-process over real DDS, and the check below
# that the tests import the installed package. test_node_console.py is left out: it starts the
# venv's roll_monitor_node, not the installed one (tested here instead).
COLCON_TEST_ARGS = [
    "test/test_colcon.py::test_under_colcon_test_the_package_is_the_installed_one",
    "test/test_golden_outputs.py",
    "test/test_node.py",
    "test/test_node_mounting.py",
    "test/test_diagnostics_parts.py",
]
NO_COLCON = (
    f"colcon is not installed in this Python ({COLCON_EXE} is missing), so the colcon route "
    f"(docs/colcon.md) is not tested: pip install -e '.[test]' (or colcon-common-extensions)"
)


def run(command, cwd, env, timeout=300):
    result = subprocess.run(
        [str(part) for part in command], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout
    )
    assert result.returncode == 0, (
        f"{' '.join(map(str, command))} -> {result.returncode}\n{result.stdout[-6000:]}\n{result.stderr[-6000:]}"
    )
    return result


def sourced(install, env):
    """The environment after `source install/setup.bash`, as a user's shell has it."""
    listing = subprocess.run(
        ["bash", "-c", f'. "{install}/setup.bash" && env -0'], env=env, capture_output=True, check=True, timeout=60
    ).stdout.decode()
    return dict(item.split("=", 1) for item in listing.split("\0") if "=" in item)


class Workspace:
    """A colcon workspace in a temporary folder; src/roll_monitor links to this checkout."""

    def __init__(self, path):
        self.path = path
        self.install = path / "install"
        self.prefix = self.install / PACKAGE
        self.share = self.prefix / "share" / PACKAGE
        self.env = {key: value for key, value in os.environ.items() if key not in ("PYTEST_ADDOPTS", "COLCON")}
        self.env.update(
            ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
            ROS_DOMAIN_ID=str(DOMAIN),
            COLCON_HOME=str(path / "colcon_home"),  # no user defaults.yaml or mixins
            PYTHONSAFEPATH="1",
        )

    def colcon(self, *args, timeout=300):
        return run([COLCON_EXE, "--log-base", self.path / "log", *args], cwd=self.path, env=self.env, timeout=timeout)


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    if os.environ.get("COLCON"):
        pytest.skip("inside colcon already: the colcon route is tested from a plain pytest run (make colcon)")
    if not COLCON_EXE.exists():
        if os.environ.get("CI") or os.environ.get("ROLL_MONITOR_REQUIRE_COLCON"):
            pytest.fail(NO_COLCON)
        pytest.skip(NO_COLCON)
    ws = Workspace(tmp_path_factory.mktemp("colcon_ws"))
    (ws.path / "src").mkdir()
    (ws.path / "src" / PACKAGE).symlink_to(ROOT, target_is_directory=True)
    ws.colcon("build", "--base-paths", "src")
    ws.env = sourced(ws.install, ws.env)
    return ws


def test_colcon_build_installs_the_launch_file_the_config_and_the_node(workspace):
    share, prefix = workspace.share, workspace.prefix
    assert (share / "package.xml").read_text() == (ROOT / "package.xml").read_text()
    for name in ("launch/roll_monitor.launch.py", "config/roll_monitor.yaml"):
        assert (share / name).read_text() == (ROOT / name).read_text(), name
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / PACKAGE).is_file()
    node = prefix / "lib" / PACKAGE / "roll_monitor_node"
    assert node.is_file() and os.access(node, os.X_OK), sorted(p.name for p in (prefix / "lib" / PACKAGE).iterdir())
    scenarios = sorted(p.name for p in (ROOT / PACKAGE / "sim" / "scenarios").glob("*.yaml"))
    installed = (prefix / "lib").glob(f"python3.*/site-packages/{PACKAGE}/sim/scenarios/*.yaml")
    assert scenarios and sorted(p.name for p in installed) == scenarios


LOOKUP = """import json, roll_monitor
from ament_index_python.packages import get_package_prefix, get_package_share_directory
print(json.dumps({"share": get_package_share_directory("roll_monitor"), "prefix": get_package_prefix("roll_monitor"),
                  "module": roll_monitor.__file__}))"""


def test_the_sourced_install_finds_the_package_as_ros2_launch_does(workspace):
    found = json.loads(run([sys.executable, "-c", LOOKUP], cwd=workspace.path, env=workspace.env, timeout=60).stdout)
    assert Path(found["share"]) == workspace.share
    assert (Path(found["share"]) / "launch" / "roll_monitor.launch.py").is_file()
    assert Path(found["prefix"]) == workspace.prefix
    module = Path(found["module"])
    assert module.is_relative_to(workspace.prefix), f"imported {module}, not the installed package"


def test_colcon_build_compiles_the_half_cycle_detector(workspace):
    """With Cython in this Python (the test extra; cython3 on a ROS machine) and a C compiler, the
    installed package imports the compiled cycles_batch, as a pip install's does."""
    pytest.importorskip("Cython", reason="Cython is not installed here: colcon build leaves cycles_batch interpreted")
    code = "import roll_monitor.core.estimation.cycles_batch as m; print(m.__file__)"
    module = Path(run([sys.executable, "-c", code], cwd=workspace.path, env=workspace.env, timeout=60).stdout.strip())
    assert module.is_relative_to(workspace.prefix) and module.suffix == ".so", module


def test_colcon_test_runs_the_package_tests_on_the_installed_package(workspace):
    workspace.colcon("test", "--base-paths", "src", "--return-code-on-test-failure", "--pytest-args", *COLCON_TEST_ARGS)
    result = workspace.colcon("test-result", "--all", "--verbose")
    cases = ElementTree.parse(workspace.path / "build" / PACKAGE / "pytest.xml").getroot().iter("testcase")
    outcome = {case.get("name"): [child.tag for child in case] for case in cases}
    assert len(outcome) >= 20, outcome  # golden bags and the in-process node tests ran
    assert not [name for name, tags in outcome.items() if tags], (outcome, result.stdout)  # none failed or skipped
    assert "test_under_colcon_test_the_package_is_the_installed_one" in outcome


def test_under_colcon_test_the_package_is_the_installed_one():
    """Run by `colcon test` (COLCON_TEST_ARGS): the package the tests import is the colcon install."""
    if not os.environ.get("COLCON"):
        pytest.skip(
            "meaningful only inside `colcon test`: "
            "test_colcon_test_runs_the_package_tests_on_the_installed_package runs it there"
        )
    module = Path(roll_monitor.__file__).resolve()
    assert not module.is_relative_to(ROOT), f"colcon test imported the source tree: {module}"
    prefixes = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    assert any(
        module.is_relative_to(p.resolve()) and (p / "share" / PACKAGE / "package.xml").is_file() for p in prefixes
    ), (module, prefixes)


def statuses(array):
    return {s.name: (s.level[0], s.hardware_id) for s in array.status}


def test_the_installed_node_with_the_installed_config_publishes_diagnostics_and_stops_on_sigint(workspace):
    node = workspace.prefix / "lib" / PACKAGE / "roll_monitor_node"  # where `ros2 run` looks
    config = workspace.share / "config" / "roll_monitor.yaml"  # the launch file's default params_file
    log = workspace.path / "node.log"
    with open(log, "w") as err:
        process = subprocess.Popen(
            [str(node), "--ros-args", "--params-file", str(config)],
            cwd=workspace.path,
            env=workspace.env,
            stdout=subprocess.DEVNULL,
            stderr=err,
        )
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=DOMAIN)
    received = []
    try:
        probe = rclpy.create_node("roll_monitor_colcon_probe", context=context)
        probe.create_subscription(DiagnosticArray, "/diagnostics", received.append, 10)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(probe)

        def inputs_level():
            return received and statuses(received[-1]).get("roll_monitor: inputs", (None,))[0]

        deadline = time.monotonic() + 40.0  # start-up (imports, DDS discovery) then imu_timeout_s
        while inputs_level() != DiagnosticStatus.ERROR[0] and time.monotonic() < deadline and process.poll() is None:
            executor.spin_once(timeout_sec=0.1)
        assert received, f"no /diagnostics from the installed node; exit {process.poll()}\n{log.read_text()}"
        status = statuses(received[-1])
        assert {"roll_monitor: inputs", "roll_monitor: stability"} <= set(status), status
        assert inputs_level() == DiagnosticStatus.ERROR[0], status  # it noticed that no IMU publishes
        assert all(hardware_id for _, hardware_id in status.values()), status
    finally:
        process.send_signal(signal.SIGINT)
        try:
            process.wait(timeout=20)
        finally:
            if process.poll() is None:
                process.kill()
            rclpy.try_shutdown(context=context)
    text = log.read_text()
    assert process.returncode == 0, text
    assert "Traceback" not in text, text


# The module a Python import names -> the package.xml key that provides it, or ("pip", name) for
# a library rosdep has no key for (checked against ros/rosdistro rosdep/python.yaml).
PROVIDERS = {
    **{
        name: name
        for name in (
            "rclpy",
            "sensor_msgs",
            "std_msgs",
            "geometry_msgs",
            "diagnostic_msgs",
            "rosgraph_msgs",
            "rcl_interfaces",
            "builtin_interfaces",
            "ament_index_python",
            "launch",
            "launch_ros",
        )
    },
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib",
    "tqdm": "python3-tqdm",
    "filterpy": "python3-filterpy-pip",
    "pytest": "python3-pytest",
    "hypothesis": "python3-hypothesis",
    "mcap": ("pip", "mcap"),
    "mcap_ros2": ("pip", "mcap-ros2-support"),
    "lz4": ("pip", "lz4"),
    "zstandard": ("pip", "zstandard"),
    "rosbags": ("pip", "rosbags"),
    "dask": ("pip", "dask"),
    "distributed": ("pip", "distributed"),
    "pyarrow": ("pip", "pyarrow"),
    "playwright": ("pip", "playwright"),
}
# Keys no import names: what they are for.
NOT_IMPORTED = {
    "ros2launch": "the `ros2 launch` command for launch/",
    "python3-colcon-common-extensions": "test_colcon.py runs colcon",
}


def imported_modules(paths):
    """Top-level names of the absolute imports in these files, less the standard library and the
    repository's own modules."""
    folders = [p for p in ROOT.iterdir() if p.is_dir() and not p.name.startswith(".")]  # not .venv, .git
    own = {p.stem for folder in folders for p in folder.rglob("*.py")} | {PACKAGE}
    found = {}
    for path in paths:
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module]
            else:
                continue
            for name in names:
                top = name.split(".")[0]
                if top not in sys.stdlib_module_names and top not in own:
                    found.setdefault(top, path.relative_to(ROOT))
    return found


def test_package_xml_declares_what_the_code_and_the_tests_import():
    tree = ElementTree.parse(ROOT / "package.xml").getroot()
    keys = {tag: {e.text.strip() for e in tree.iter(tag)} for tag in ("depend", "exec_depend", "test_depend")}
    runtime, testing = keys["depend"] | keys["exec_depend"], keys["test_depend"]
    documents = [(ROOT / name).read_text() for name in ("package.xml", "docs/colcon.md")]
    package = imported_modules([*(ROOT / PACKAGE).rglob("*.py"), *(ROOT / "launch").glob("*.py")])
    tests = imported_modules((ROOT / "test").rglob("*.py"))
    problems, used = [], set()
    for modules, declared, where in ((package, runtime, "exec_depend"), (tests, runtime | testing, "test_depend")):
        for module, path in sorted(modules.items()):
            provider = PROVIDERS.get(module)
            if provider is None:
                problems.append(
                    f"{path} imports {module}: add its rosdep key to package.xml as {where} "
                    f"(see rosdep/python.yaml), or name it as pip-only there and in docs/colcon.md, "
                    f"then in PROVIDERS here"
                )
            elif isinstance(provider, tuple):
                word = re.compile(rf"(?<![\w-]){re.escape(provider[1])}(?![\w-])")
                if not all(word.search(text) for text in documents):
                    problems.append(
                        f"{path} imports {module}, pip-only: name {provider[1]} in package.xml and docs/colcon.md"
                    )
            else:
                used.add(provider)
                if provider not in declared:
                    problems.append(f"{path} imports {module}: package.xml lacks <{where}>{provider}</{where}>")
    stale = (runtime | testing) - used - set(NOT_IMPORTED)
    problems += [f"package.xml declares {key}, which nothing imports" for key in sorted(stale)]
    assert not problems, "\n".join(problems)
