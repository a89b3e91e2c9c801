"""
A real `colcon build` of the package, and the executable found the way `ros2 run` finds it.

`ros2 run PKG EXE` looks up PKG's prefix in the ament index (AMENT_PREFIX_PATH) and runs
<prefix>/lib/PKG/EXE; this does the same with ament_index_python and checks it publishes.
"""

import os
import shutil
import subprocess
import sys

from conftest import python_env, REPO
from geometry_msgs.msg import PoseStamped
import pytest
from ros_harness import ensure_rclpy, Probe, unique_namespace

IGNORE = shutil.ignore_patterns('.venv', 'build', 'install', 'log', '.git', '__pycache__',
                                'out', '.pytest_cache', 'saddle_planner_*', '*.egg-info')


@pytest.fixture(scope='module')
def workspace(tmp_path_factory):
    root = tmp_path_factory.mktemp('colcon_ws')
    shutil.copytree(REPO, root / 'src' / 'saddle_planner', ignore=IGNORE)
    colcon = os.path.join(os.path.dirname(sys.executable), 'colcon')
    result = subprocess.run([colcon, 'build', '--base-paths', 'src'], cwd=root,
                            capture_output=True, text=True, env=python_env(), timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    return root


def installed_env(workspace):
    env = python_env()
    prefix = workspace / 'install' / 'saddle_planner'
    site = next(prefix.glob('lib/python3*/site-packages'))
    env['PYTHONPATH'] = str(site)            # the installed copy, not this source tree
    env['AMENT_PREFIX_PATH'] = str(prefix) + os.pathsep + env.get('AMENT_PREFIX_PATH', '')
    return env


def test_layout(workspace):
    share = workspace / 'install/saddle_planner/share/saddle_planner'
    assert (share / 'package.xml').is_file()
    assert (share / 'config/subjects/default.yaml').is_file()
    assert (share / 'launch/planner.launch.py').is_file()
    marker = workspace / 'install/saddle_planner/share/ament_index/resource_index/packages'
    assert (marker / 'saddle_planner').is_file()
    for executable in ('planner', 'speed_profile', 'replay', 'gait'):
        path = workspace / 'install/saddle_planner/lib/saddle_planner' / executable
        assert path.is_file() and os.access(path, os.X_OK), executable


def test_found_through_the_ament_index_and_publishes(workspace, tmp_path):
    env = installed_env(workspace)
    lookup = subprocess.run(
        [sys.executable, '-c',
         'import os, ament_index_python, saddle_planner; '
         'prefix = ament_index_python.get_package_prefix("saddle_planner"); '
         'print(os.path.join(prefix, "lib", "saddle_planner", "planner")); '
         'print(saddle_planner.__file__)'],
        capture_output=True, text=True, env=env, timeout=60, cwd=tmp_path)
    assert lookup.returncode == 0, lookup.stderr
    executable, module = lookup.stdout.split()
    assert str(workspace / 'install') in module          # the installed package is imported
    installed = workspace / 'install/saddle_planner/share/saddle_planner/config/subjects'
    ensure_rclpy()
    namespace = unique_namespace()
    # The installed file, keyed for the namespaced node it is run as (a file keyed
    # `saddle_planner:` does not apply under a namespace, and the node refuses it).
    params = tmp_path / 'default.yaml'
    params.write_text((installed / 'default.yaml').read_text().replace(
        'saddle_planner:', f'{namespace}/saddle_planner:', 1))
    probe = Probe(namespace)
    store = probe.subscribe('com_setpoint', PoseStamped)
    process = subprocess.Popen([executable, '--ros-args', '--params-file', str(params),
                                '-r', f'__ns:={namespace}'], env=env, cwd=tmp_path,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        assert probe.spin_until(lambda: len(store) > 20, 20.0), 'the installed planner is silent'
    finally:
        process.terminate()
        output = process.communicate(timeout=15)[0]
        probe.close()
    assert 'configured: subject typical_adult' in output


def test_installed_gait_command(workspace, tmp_path):
    gait = workspace / 'install/saddle_planner/lib/saddle_planner/gait'
    result = subprocess.run([str(gait), 'table', '--speeds', '1.4', '--json'],
                            capture_output=True, text=True, env=installed_env(workspace),
                            timeout=60, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert '"t_step"' in result.stdout


def test_installed_replay_command(workspace, tmp_path):
    """`ros2 run saddle_planner replay` runs the module its entry point names (node/replay.py)."""
    replay = workspace / 'install/saddle_planner/lib/saddle_planner/replay'
    result = subprocess.run([str(replay), '--help'], capture_output=True, text=True,
                            env=installed_env(workspace), timeout=60, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith('usage: replay'), result.stdout
