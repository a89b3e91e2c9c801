"""The launch file: loads and names both nodes (skipped where `launch` is not installed)."""

import importlib.util

from conftest import REPO
import pytest


def test_launch_description():
    pytest.importorskip('launch')
    pytest.importorskip('launch_ros')
    from launch_ros.actions import Node
    spec = importlib.util.spec_from_file_location('planner_launch',
                                                  REPO / 'launch/planner.launch.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    description = module.generate_launch_description()
    nodes = [e for e in description.entities if isinstance(e, Node)]
    assert len(nodes) == 2
