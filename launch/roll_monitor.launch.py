"""Start roll_monitor_node with a params file and the input topics remapped.

    ros2 launch roll_monitor roll_monitor.launch.py params_file:=/ship/roll_monitor.yaml \
        imu_topic:=/ins/imu speed_topic:=/nav/twist heading_topic:=/nav/heading_deg

Defaults: the installed share/roll_monitor/config/roll_monitor.yaml and the default topic names.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

# default input name -> (launch argument, description)
REMAPS = {
    "imu/data": ("imu_topic", "sensor_msgs/Imu input"),
    "speed": ("speed_topic", "geometry_msgs/TwistStamped speed input"),
    "heading": ("heading_topic", "std_msgs/Float64 heading input, deg true"),
    "wave/period": ("wave_period_topic", "std_msgs/Float64 wave period input, s"),
    "wave/direction": ("wave_direction_topic", "std_msgs/Float64 wave direction input, deg true from"),
}


def generate_launch_description():
    default_params = os.path.join(get_package_share_directory("roll_monitor"), "config", "roll_monitor.yaml")
    arguments = [
        DeclareLaunchArgument(
            "params_file",
            default_value=default_params,
            description="ROS parameters YAML (ship particulars, thresholds)",
        ),
        DeclareLaunchArgument("namespace", default_value="", description="namespace of the node"),
        DeclareLaunchArgument(
            "use_sim_time", default_value="false", description="true when replaying a bag with --clock"
        ),
    ]
    arguments += [
        DeclareLaunchArgument(arg, default_value=topic, description=text) for topic, (arg, text) in REMAPS.items()
    ]
    node = Node(
        package="roll_monitor",
        executable="roll_monitor_node",
        name="roll_monitor",
        namespace=LaunchConfiguration("namespace"),
        parameters=[
            LaunchConfiguration("params_file"),
            {"use_sim_time": ParameterValue(LaunchConfiguration("use_sim_time"), value_type=bool)},
        ],
        remappings=[(topic, LaunchConfiguration(arg)) for topic, (arg, _) in REMAPS.items()],
        output="screen",
        emulate_tty=True,
    )
    return LaunchDescription([*arguments, node])
