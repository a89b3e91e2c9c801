"""Package layout of saddle_planner as `ros2 pkg create --build-type ament_python` makes it."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'saddle_planner'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*', 'bench']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config/subjects', glob('config/subjects/*.yaml')),
        ('share/' + package_name + '/launch', glob('launch/*.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='saddle_planner developers',
    maintainer_email='saddle-planner@example.com',
    description='Saddle-space gait planner: CoM and foot setpoints for exoskeletons.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'gait = saddle_planner.cli.gait:main',
            'planner = saddle_planner.node.main:main',
            'speed_profile = saddle_planner.node.speed_profile:main',
            'replay = saddle_planner.node.replay:main',
        ],
    },
)
