"""ament_python package roll_monitor; also a plain pip package (ROS wheels in the `ros` extra)."""

import warnings
from glob import glob

from setuptools import Extension, find_packages, setup

PACKAGE = "roll_monitor"


def compiled_modules() -> list[Extension]:
    """The half-cycle detector's batch loop (cycles_batch.py, typed by cycles_batch.pxd) compiled by
    Cython: a replay's hottest loop, the same results bit for bit. Optional at every step: without
    Cython (colcon on a ROS machine without the cython3 package) or without a C compiler the build goes on
    and the module runs interpreted. `-ffp-contract=off`: no fused multiply-adds, whose single
    rounding would differ from Python's two (the default on aarch64)."""
    try:
        from Cython.Build import cythonize
        from Cython.Compiler.Errors import CompileError
    except ImportError:
        return []
    module = f"{PACKAGE}.core.estimation.cycles_batch"
    source = module.replace(".", "/") + ".py"
    extension = Extension(module, [source], extra_compile_args=["-ffp-contract=off"])
    # annotation_typing off: the .py's annotations are for mypy and the reader, the .pxd's types for C
    directives = {"language_level": 3, "annotation_typing": False}
    try:
        compiled = cythonize([extension], compiler_directives=directives, quiet=True)
    except CompileError as error:  # a Cython that cannot translate it: the module runs interpreted
        warnings.warn(f"{source} not compiled: {error}", stacklevel=1)
        return []
    for built in compiled:
        built.optional = True  # a failed C build warns and goes on (cythonize drops the attribute)
    return compiled


setup(
    name=PACKAGE,
    version="0.1.0",
    description="Ship roll monitor: T0, damping, GM, synchronous/parametric roll warnings, advice",
    license="Apache-2.0",
    python_requires=">=3.10",
    packages=find_packages(exclude=["test", "test.*"]),
    package_data={PACKAGE: ["sim/scenarios/*.yaml", "sim/voyages/*.yaml", "display/static/*"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
    ],
    install_requires=[
        "numpy>=1.24",
        "scipy>=1.10",
        "filterpy>=1.4.5",
        "mcap>=1.1",
        "mcap-ros2-support>=0.5",
        "pyyaml>=6.0",
        "matplotlib>=3.7",  # report and polar plots
        "tqdm>=4.60",  # progress bar for long bags
        "dask[distributed]>=2024.1",  # roll-monitor fleet: one task per voyage on a local or existing cluster
        "pyarrow>=14",  # roll-monitor fleet: the Parquet and CSV tables
    ],
    extras_require={
        "ros": [
            "ros-jazzy-rclpy",
            "ros-jazzy-common-interfaces",
            "ros-jazzy-rmw-fastrtps-cpp",
        ],
        # colcon from PyPI: test/test_colcon.py builds and tests the package in a colcon workspace;
        # playwright drives the system Chromium (apt-get install chromium); no browser download
        # ruff and mypy: `make lint` (ruff.toml, setup.cfg [mypy]); types-PyYAML: yaml's stubs for mypy
        # Cython: test_colcon's `colcon build` compiles the half-cycle detector as pip's build does
        "test": [
            "pytest>=7",
            "hypothesis>=6",
            "rosbags>=0.9",
            "colcon-common-extensions>=0.3",
            "playwright>=1.40",
            "ruff>=0.6",
            "mypy>=1.10",
            "types-PyYAML>=6.0",
            "Cython>=3.0",
        ],
    },
    ext_modules=compiled_modules(),
    zip_safe=False,
    entry_points={
        "console_scripts": [
            "roll-monitor = roll_monitor.cli:main",
            "roll_monitor_node = roll_monitor.ros.node:main",
        ],
    },
)
