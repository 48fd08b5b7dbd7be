<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>roll_monitor</name>
  <version>0.1.0</version>
  <description>Onboard roll monitor: natural roll period, damping and GM from the IMU, synchronous and
    parametric roll warnings, and speed/heading advice. The same engine replays MCAP bags offline.</description>
  <maintainer email="roll-monitor@example.org">roll_monitor developers</maintainer>
  <license>Apache-2.0</license>

  <!-- ROS 2 packages: the node, its messages, and what the launch file imports. -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ros2launch</exec_depend>

  <!-- Python libraries with a rosdep key (ros/rosdistro rosdep/python.yaml). -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-filterpy-pip</exec_depend>
  <!-- pip only, no rosdep key: install them with `pip install mcap mcap-ros2-support`
       (docs/colcon.md); mcap brings lz4 and zstandard, which roll_monitor.io.bag imports too
       (Debian and Ubuntu package them as python3-lz4 and python3-zstandard, but rosdep has
       no key for either). setup.py install_requires has mcap and mcap-ros2-support.
       `roll-monitor fleet` needs dask, distributed (`pip install "dask[distributed]"`) and pyarrow. -->

  <!-- Optional: setup.py compiles the half-cycle detector's batch loop with Cython and the C
       compiler (build-essential, python3-dev); without them the same module runs interpreted. -->
  <build_depend>cython3</build_depend>

  <test_depend>builtin_interfaces</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-colcon-common-extensions</test_depend>
  <!-- test, pip only: `pip install rosbags` (test_bag.py reads our bags with it) and playwright
       (test_display.py drives the system Chromium with it: `apt-get install chromium`). -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
