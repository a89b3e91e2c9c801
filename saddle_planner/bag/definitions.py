"""
Message definitions and type hashes the way rosbag2 stores them in MCAP.

A definition is the type's `.msg` text followed by every dependency's behind a line of `=`; the
hash is the RIHS01 `topic_type_hash`. Both come from the installed interface packages: through
the ament index on a ROS install, from `<sys.prefix>/share` in a plain venv.
"""

import functools
import json
import os
import sys

PRIMITIVES = {'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
              'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'}
SEPARATOR = '=' * 80


class MissingDefinition(LookupError):
    """A message type's definition is not installed."""


def share_directory(package):
    """Return the package's share directory (ament index first, then the venv's prefix)."""
    try:
        from ament_index_python.packages import get_package_share_directory
        return get_package_share_directory(package)
    except Exception:
        path = os.path.join(sys.prefix, 'share', package)
        if os.path.isdir(path):
            return path
    raise MissingDefinition(f'package {package!r} is not installed (no share/{package})')


def _split(type_name):
    package, _, name = type_name.replace('/msg/', '/').partition('/')
    if not name:
        raise MissingDefinition(f'{type_name!r} is not of the form pkg/msg/Type')
    return package, name


def _interface_file(type_name, extension):
    """Return the text of `share/<pkg>/msg/<Type>.<extension>`; raise MissingDefinition."""
    package, name = _split(type_name)
    path = os.path.join(share_directory(package), 'msg', f'{name}.{extension}')
    try:
        with open(path, encoding='utf-8') as stream:
            return stream.read()
    except OSError:
        raise MissingDefinition(f'{type_name}: no {path}') from None


@functools.lru_cache(maxsize=None)
def msg_text(type_name):
    """Return the `.msg` text of `pkg/msg/Type`."""
    return _interface_file(type_name, 'msg')


def dependencies(type_name):
    """Return the non-primitive field types of a message, as pkg/msg/Type."""
    package, _ = _split(type_name)
    found = []
    for line in msg_text(type_name).splitlines():
        line = line.split('#', 1)[0].strip()
        if not line:
            continue
        field_type = line.split()[0]          # constants are primitive: skipped below
        base = field_type.split('[')[0].split('<=')[0]
        if base in PRIMITIVES:
            continue
        if '/' in base:
            dep_package, dep_name = base.split('/')[0], base.split('/')[-1]
        elif base == 'Header':
            dep_package, dep_name = 'std_msgs', 'Header'
        else:
            dep_package, dep_name = package, base
        found.append(f'{dep_package}/msg/{dep_name}')
    return found


@functools.lru_cache(maxsize=None)
def full_definition(type_name):
    """Return the type's text, then each dependency (depth first, sorted) behind `=` lines."""
    seen, order = set(), []

    def visit(name):
        for dependency in sorted(set(dependencies(name))):
            if dependency not in seen:
                seen.add(dependency)
                order.append(dependency)
                visit(dependency)
    visit(type_name)
    parts = [msg_text(type_name).rstrip('\n')]
    for dependency in order:
        package, name = _split(dependency)
        parts.append(f'{SEPARATOR}\nMSG: {package}/{name}\n{msg_text(dependency).rstrip()}')
    return '\n'.join(parts) + '\n'


@functools.lru_cache(maxsize=None)
def type_hash(type_name):
    """Return the RIHS01 hash rosbag2 records as `topic_type_hash` ('' if not installed)."""
    try:
        package, name = _split(type_name)
        hashes = json.loads(_interface_file(type_name, 'json'))['type_hashes']
    except (MissingDefinition, KeyError, TypeError, ValueError):
        return ''
    wanted = f'{package}/msg/{name}'
    return next((h['hash_string'] for h in hashes if h['type_name'] == wanted), '')


INFINITE = {'sec': 9223372036, 'nsec': 854775807}


def qos_dict(reliable=True, transient_local=False, depth=1):
    """Return one offered QoS profile in rosbag2's Jazzy (version 9) form."""
    return {'history': 'keep_last', 'depth': depth,
            'reliability': 'reliable' if reliable else 'best_effort',
            'durability': 'transient_local' if transient_local else 'volatile',
            'deadline': dict(INFINITE), 'lifespan': dict(INFINITE), 'liveliness': 'automatic',
            'liveliness_lease_duration': dict(INFINITE),
            'avoid_ros_namespace_conventions': False}
