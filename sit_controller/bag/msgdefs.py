"""Message definitions as rosbag2 stores them in MCAP schemas, and type hashes for metadata.yaml.

rosbag2 (rosbag2_cpp LocalMessageDefinitionSource) writes a schema with encoding `ros2msg` whose data
is the type's own .msg text followed, for every dependency not yet written (depth first, each
level's dependencies in sorted order), by a newline, a line of 80 '=', `MSG: <dep as written>` and
the dependency's .msg text. Dependencies are field types that are not primitives; a type written
without a package gets the package of the file it appears in. We read the .msg files installed in
the interface packages' share directories (found through AMENT_PREFIX_PATH, or the Python prefix
for pip-installed interface wheels).
"""
from __future__ import annotations

import functools
import json
import os
import re
import sys
from pathlib import Path

DELIMITER = '=' * 80 + '\n'
# a field type at the start of a line: 'pkg/Type', 'Type' or a primitive, with an optional array suffix
_FIELD_TYPE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')
_PRIMITIVES = frozenset(('bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
                         'int32', 'uint32', 'int64', 'uint64', 'string'))
_NAME = r'[a-zA-Z][a-zA-Z0-9_]*'
_TYPE_NAME = re.compile(rf'^({_NAME})/(?:({_NAME})/)?({_NAME})$')
_MAX_DEPTH = 50


class DefinitionNotFoundError(LookupError):
    """No installed interface file for a message type."""


def split_type_name(type_name: str) -> tuple[str, str, str]:
    """'sensor_msgs/msg/JointState' or 'sensor_msgs/JointState' -> ('sensor_msgs', 'msg', 'JointState')."""
    match = _TYPE_NAME.match(type_name)
    if match is None:
        raise ValueError(f"message type '{type_name}' is not of the form 'package/msg/Type'")
    package, namespace, name = match.groups()
    return package, namespace or 'msg', name


def _share_roots() -> list[Path]:
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    prefixes.append(sys.prefix)
    return [Path(p) / 'share' for p in dict.fromkeys(prefixes)]


def interface_file(type_name: str, extension: str) -> Path:
    """The installed `<share>/<package>/<namespace>/<Type><extension>` file of a type."""
    package, namespace, name = split_type_name(type_name)
    searched = []
    for root in _share_roots():
        path = root / package / namespace / f'{name}{extension}'
        if path.is_file():
            return path
        searched.append(str(path))
    raise DefinitionNotFoundError(f"no {extension} file for '{type_name}' (looked at {', '.join(searched)})")


def _dependencies(text: str, package: str) -> list[str]:
    found = set()
    for match in _FIELD_TYPE.finditer(text):
        field_type = match.group(1)
        if field_type in _PRIMITIVES:
            continue
        found.add(field_type if '/' in field_type else f'{package}/{field_type}')
    return sorted(found)


@functools.cache
def _msg_text(type_name: str) -> str:
    return interface_file(type_name, '.msg').read_text()


@functools.cache
def full_message_definition(type_name: str) -> str:
    """The concatenated `ros2msg` definition rosbag2 writes into the MCAP schema of `type_name`."""
    seen: set[str] = set()

    def append(name: str, depth: int) -> str:
        if depth <= 0:
            raise RecursionError(f'message definition of {type_name} nests deeper than {_MAX_DEPTH} levels')
        text = _msg_text(name)
        result = text
        for dependency in _dependencies(text, split_type_name(name)[0]):
            if dependency not in seen:
                seen.add(dependency)
                result += '\n' + DELIMITER + f'MSG: {dependency}\n' + append(dependency, depth - 1)
        return result

    return append(type_name, _MAX_DEPTH)


@functools.cache
def type_description_hash(type_name: str) -> str:
    """The RIHS01 type hash of `type_name` (from its installed type-description .json), or ''."""
    package, namespace, name = split_type_name(type_name)
    canonical = f'{package}/{namespace}/{name}'
    try:
        description = json.loads(interface_file(canonical, '.json').read_text())
    except (DefinitionNotFoundError, ValueError):
        return ''
    for entry in description.get('type_hashes', []):
        if entry.get('type_name') == canonical:
            return entry.get('hash_string', '')
    return ''
