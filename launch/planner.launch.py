"""Start the planner on a subject file and a speed profile that drives it (`ros2 launch`)."""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    """Arguments: params_file (default: the embedded default subject's file), preset."""
    params_file = LaunchConfiguration('params_file')
    return LaunchDescription([
        DeclareLaunchArgument(
            'params_file',
            default_value=PathJoinSubstitution(
                [FindPackageShare('saddle_planner'), 'config', 'subjects', 'default.yaml']),
            description='subject / node parameter YAML'),
        DeclareLaunchArgument('preset', default_value='demo',
                              description='speed_profile preset: demo, ramp or stop'),
        Node(package='saddle_planner', executable='planner', name='saddle_planner',
             parameters=[params_file], output='screen'),
        Node(package='saddle_planner', executable='speed_profile', name='speed_profile',
             arguments=['--preset', LaunchConfiguration('preset')], output='screen'),
    ])
