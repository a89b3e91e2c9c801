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


#: Longest a `gait` command may run in a test (s): the longest of the timeouts the test files
#: each gave their own copy of this runner (test_slow_walking's).
GAIT_TIMEOUT = 300


def gait(*args, cwd=None, env=None):
    """Run `python -m saddle_planner args` (the `gait` command line) to its end in a subprocess."""
    return subprocess.run([sys.executable, '-m', 'saddle_planner', *map(str, args)],
                          capture_output=True, text=True, env=env or python_env(),
                          cwd=cwd or REPO, timeout=GAIT_TIMEOUT)
