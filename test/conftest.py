"""Shared fixtures: paths, the default subject, subject files written for a test, `gait`."""

import os
import pathlib
import subprocess
import sys

import pytest

REPO = pathlib.Path(__file__).resolve().parents[1]
SHARED = REPO.parent / 'shared'
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / 'test'))
# Each test run gets its own DDS domain on this host only (scripts/test sets them too); the node
# processes the tests start inherit these.
os.environ.setdefault('ROS_DOMAIN_ID', str(os.getpid() % 90 + 1))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'

from saddle_planner.model import SubjectParameters  # noqa: E402

#: The bundled subject files, and the gait-lab trials beside the repo (shared/, read-only).
DEFAULT_SUBJECT = REPO / 'config' / 'subjects' / 'default.yaml'
TALL_SUBJECT = REPO / 'config' / 'subjects' / 'tall_subject.yaml'
GAIT_LAB = SHARED / 'fixtures' / 'gait_lab'
#: Slow walking speeds (m/s) the default subject must walk, and `gait compare`'s default speeds.
SLOW_SPEEDS = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
COMPARE_SPEEDS = [0.7, 1.0, 1.3, 1.6]


def pytest_collection_modifyitems(items):
    """Mark each test `unit` or `integration` by its folder, so `-m unit` selects the fast ones."""
    for item in items:
        parts = pathlib.Path(str(item.fspath)).relative_to(REPO / 'test').parts
        if parts[0] in ('unit', 'integration'):
            item.add_marker(parts[0])


@pytest.fixture
def subject():
    return SubjectParameters()


@pytest.fixture
def repo():
    return REPO


@pytest.fixture
def shared():
    if not SHARED.is_dir():
        pytest.skip(f'shared/ not found beside the repo at {SHARED}')
    return SHARED


def section(key, body):
    """Return a section `key:` holding `ros__parameters:` `body` (lines, 4-space indented)."""
    return f'"{key}":\n  ros__parameters:\n' + ''.join(f'    {line}\n' for line in body)


def subject_yaml(values, node='saddle_planner'):
    """Return a node parameter file holding `values` under `subject:` (values as repr)."""
    lines = [f'{node}:', '  ros__parameters:', '    subject:']
    for key, value in values.items():
        text = f'"{value}"' if isinstance(value, str) else repr(value)
        lines.append(f'      {key}: {text}')
    return '\n'.join(lines) + '\n'


@pytest.fixture
def write_subject(tmp_path):
    """Write a subject file from a mapping; returns its path."""
    def write(values, name='subject.yaml'):
        path = tmp_path / name
        path.write_text(subject_yaml(values))
        return path
    return write


@pytest.fixture
def probe():
    """Yield a test-side ROS node in a namespace of its own (see ros_harness.Probe)."""
    from ros_harness import ensure_rclpy, Probe, unique_namespace
    ensure_rclpy()
    probe = Probe(unique_namespace())
    yield probe
    probe.close()


def python_env():
    """Return the environment for child Pythons: the parent's whole (ROS wheels need it)."""
    env = dict(os.environ)
    env['PYTHONPATH'] = str(REPO) + os.pathsep + env.get('PYTHONPATH', '')
    return env


#: The `gait` command line's commands, in the order its help lists them.
GAIT_COMMANDS = ('table', 'generate', 'plot', 'compare', 'fit', 'bag', 'replan', 'animate',
                 'urdf')

#: Longest a `gait` command may run in a test (s): the longest of the timeouts the test files
#: each gave their own copy of this runner (test_slow_walking's).
GAIT_TIMEOUT = 300


def gait(*args, cwd=None, env=None):
    """Run `python -m saddle_planner args` (the `gait` command line) to its end in a subprocess."""
    return subprocess.run([sys.executable, '-m', 'saddle_planner', *map(str, args)],
                          capture_output=True, text=True, env=env or python_env(),
                          cwd=cwd or REPO, timeout=GAIT_TIMEOUT)


@pytest.fixture(scope='module')
def walk():
    """Time and markers (m) of the default subject walking at 1.2 m/s, 100 Hz."""
    from gait_lab_synthetic import planned_markers
    return planned_markers(SubjectParameters(), 1.2)


@pytest.fixture(scope='module')
def synthetic(tmp_path_factory):
    """TRC trials (walking +x and -x) and C3D trials of the tall subject at three speeds."""
    from gait_lab_synthetic import synthetic_trials
    return synthetic_trials(tmp_path_factory.mktemp('synthetic'))


@pytest.fixture(scope='module')
def undamaged_bag(tmp_path_factory):
    """Return (file, its bytes, [(offset, end, {(topic, log_time)})] of every chunk)."""
    from session_bags import undamaged_session
    return undamaged_session(tmp_path_factory.mktemp('damage') / 'walk')


@pytest.fixture
def small_disk(tmp_path):
    """Mount a 256 KiB tmpfs and unmount it after the test; None where mounting is not allowed."""
    mount = tmp_path / 'small'
    mount.mkdir()
    result = subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=256k', 'tmpfs', str(mount)],
                            capture_output=True)
    if result.returncode != 0:
        yield None
        return
    yield mount
    subprocess.run(['umount', str(mount)], capture_output=True)
