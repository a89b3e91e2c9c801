"""package.xml names a dependency for every module the package imports at run time."""

import ast
import sys
import xml.etree.ElementTree as ElementTree

from conftest import REPO

#: Python module -> rosdep key, where they differ (rosdistro rosdep/python.yaml). zstandard has
#: no key of its own: the `mcap` package requires it, so the key that brings mcap brings it.
ROSDEP_KEYS = {'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'yaml': 'python3-yaml',
               'matplotlib': 'python3-matplotlib', 'mcap': 'mcap-ros2-support',
               'zstandard': 'mcap-ros2-support'}
#: Modules with no rosdep key, imported only by one optional feature: package.xml must say so
#: in a comment naming the module (and the README how to install it).
OPTIONAL = {'c3d', 'imageio_ffmpeg'}


def imported_modules(paths):
    """Return the top-level modules imported by these files, outside the standard library."""
    found = set()
    for path in paths:
        for node in ast.walk(ast.parse(path.read_text(encoding='utf-8'))):
            if isinstance(node, ast.Import):
                found.update(alias.name.split('.')[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                found.add(node.module.split('.')[0])
    return {name for name in found
            if name not in sys.stdlib_module_names and name != 'saddle_planner'}


def run_depends():
    root = ElementTree.parse(REPO / 'package.xml').getroot()
    assert root.get('format') == '3'
    return {element.text.strip() for element in root
            if element.tag in ('depend', 'exec_depend')}


def test_every_runtime_import_has_an_exec_depend():
    modules = imported_modules(sorted((REPO / 'saddle_planner').rglob('*.py'))
                               + sorted((REPO / 'launch').glob('*.py')))
    assert {'rclpy', 'numpy', 'mcap', 'launch_ros'} <= modules     # the scan sees imports
    depends = run_depends()
    missing = sorted(ROSDEP_KEYS.get(name, name) for name in modules - OPTIONAL
                     if ROSDEP_KEYS.get(name, name) not in depends)
    assert not missing, f'package.xml lacks exec_depend for: {", ".join(missing)}'
    text = (REPO / 'package.xml').read_text()
    readme = (REPO / 'README.md').read_text()
    for name in OPTIONAL & modules:
        assert f'optional: {name}' in text and f'pip install {name}' in readme, name


def test_the_launch_file_can_be_run_with_ros2_launch():
    assert 'ros2launch' in run_depends()
