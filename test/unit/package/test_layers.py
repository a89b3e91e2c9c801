"""The layers import only downwards: the model core has no ROS, bag/ knows nothing of node/."""

import ast

from conftest import REPO

PACKAGE = REPO / 'saddle_planner'
ROS = ('rclpy', 'rcl_interfaces', 'builtin_interfaces', 'geometry_msgs', 'std_msgs', 'nav_msgs',
       'visualization_msgs', 'diagnostic_msgs', 'lifecycle_msgs', 'std_srvs', 'rosgraph_msgs')


def module_imports(path, top_level_only=False):
    """Return (absolute module names, relative targets) imported by a file."""
    tree = ast.parse(path.read_text(encoding='utf-8'))
    nodes = tree.body if top_level_only else ast.walk(tree)
    absolute, relative = set(), set()
    for node in nodes:
        if isinstance(node, ast.Import):
            absolute.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                relative.add('.' * node.level + (node.module or ''))
            else:
                absolute.add(node.module)
    return absolute, relative


def test_the_model_core_imports_no_ros():
    for path in sorted((PACKAGE / 'model').glob('*.py')):
        absolute, _ = module_imports(path)
        assert not [m for m in absolute if m.split('.')[0] in ROS], path


def test_bag_imports_nothing_from_node_or_analysis():
    for path in sorted((PACKAGE / 'bag').glob('*.py')):
        _, relative = module_imports(path)
        assert not [m for m in relative if m.startswith(('..node', '..analysis', '..cli'))], path


def test_bag_holds_no_rclpy_node():
    """The rclpy executables (planner, speed_profile, replay) live in node/, none in bag/."""
    for path in sorted((PACKAGE / 'bag').glob('*.py')):
        absolute, _ = module_imports(path)
        assert not [m for m in absolute if m.split('.')[0] == 'rclpy'
                    and m != 'rclpy.serialization'], path


def test_the_session_contract_and_the_pure_node_parts_import_no_rclpy():
    paths = [PACKAGE / 'session.py', PACKAGE / 'units.py'] + [
        PACKAGE / 'node' / f'{name}.py' for name in (
            'command_gate', 'health', 'plan_ahead', 'realtime', 'ticker', 'messages',
            'activation', 'commands', 'housekeeping', 'parameter_routing', 'status', 'throttle')]
    for path in paths:
        absolute, _ = module_imports(path)
        assert not [m for m in absolute if m.split('.')[0] == 'rclpy'], path


def test_the_model_imports_only_earlier_layers_even_inside_functions():
    from saddle_planner.model import LAYERS
    modules = sorted(p.stem for p in (PACKAGE / 'model').glob('*.py') if p.stem != '__init__')
    assert sorted(LAYERS) == modules, 'every model module has its place in model.LAYERS'
    for index, name in enumerate(LAYERS):
        absolute, relative = module_imports(PACKAGE / 'model' / f'{name}.py')
        assert not [m for m in relative if not m.startswith('.') or m.startswith('..')], (
            f'model/{name}.py imports from outside model/: {relative}')
        targets = {m.lstrip('.').split('.')[0] for m in relative}
        later = targets - set(LAYERS[:index])
        assert not later, f'model/{name}.py imports {later}, not below it in {LAYERS}'
        assert not [m for m in absolute if m.split('.')[0] == 'saddle_planner'], name


def test_no_import_cycle_between_the_packages_function_bodies_included():
    """The sub-packages (model, analysis, cli, node, bag, ...) import each other acyclically."""
    edges = {}
    for path in PACKAGE.rglob('*.py'):
        parts = path.relative_to(PACKAGE).parts
        here = parts[0] if len(parts) > 1 else path.stem
        _, relative = module_imports(path)
        root = len(parts)               # this many dots reach the package root from here
        for target in relative:
            dots = len(target) - len(target.lstrip('.'))
            name = target.lstrip('.')
            if dots != root or not name:     # inside its own sub-package, or root modules
                continue
            there = name.split('.')[0]
            if there != here:
                edges.setdefault(here, set()).add(there)

    def reaches(start, goal, seen=()):
        return any(nxt == goal or (nxt not in seen and reaches(nxt, goal, seen + (nxt,)))
                   for nxt in edges.get(start, ()))
    cycles = sorted(p for p in edges if reaches(p, p))
    assert not cycles, {p: sorted(edges[p]) for p in cycles}
