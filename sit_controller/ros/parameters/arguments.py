"""The nodes' --params-file arguments checked before rcl reads them, and the command line's remaps.

rcl starts a node on its defaults without a word when a parameter file has no section for it, and
names neither line nor column when a file is not YAML; these checks refuse both, naming the file.
"""
from __future__ import annotations

import itertools
import os

from sit_controller.core.param_spec import ConfigError
from sit_controller.core.params_file import matching_sections, read_yaml

MAX_PARAMETER_FILE_BYTES = 1 << 20     # 1 MiB: a parameter file of these nodes is a few kB


def ros_arguments(argv: list[str]) -> list[str]:
    """The arguments between each --ros-args and the next '--' (or the end)."""
    ros, inside = [], False
    for arg in argv:
        if arg == '--ros-args':
            inside = True
        elif arg == '--':
            inside = False
        elif inside:
            ros.append(arg)
    return ros


def parameter_file_paths(argv: list[str]) -> list[str]:
    """The files of the --params-file arguments, in order."""
    return [path for flag, path in itertools.pairwise(ros_arguments(argv)) if flag == '--params-file']


def node_fully_qualified_name(argv: list[str], node_name: str) -> str:
    """The node's name after the command line's `-r [node:]__ns:=` / `__node:=` remaps (as rcl applies
    them: a rule with a node prefix applies only to that node)."""
    namespace, name = '/', node_name
    for flag, rule in itertools.pairwise(ros_arguments(argv)):
        if flag not in ('-r', '--remap') or ':=' not in rule:
            continue
        source, target = rule.split(':=', 1)
        node, _, source = source.rpartition(':')
        if node and node != node_name:
            continue
        if source == '__ns':
            namespace = target if target.startswith('/') else '/' + target
        elif source in ('__node', '__name'):
            name = target
    return namespace.rstrip('/') + '/' + name


def _check_size(path: str) -> None:
    try:
        size = os.stat(path).st_size
    except OSError as err:
        raise ConfigError(path, None, f'a readable YAML file ({err.strerror})') from err
    if size > MAX_PARAMETER_FILE_BYTES:
        raise ConfigError(path, f'{size} bytes',
                          f'at most {MAX_PARAMETER_FILE_BYTES} bytes (a parameter file of this node is a few kB)')


def check_parameter_file(path: str, fully_qualified_name: str) -> None:
    """Refuse a parameter file that would start the node on its defaults without a word: over
    MAX_PARAMETER_FILE_BYTES, not UTF-8 text, not YAML, not a mapping (empty, a scalar), or with no
    section for this node (its name, its namespaced name, a wildcard such as '/**'). ConfigError
    names the file and the sections found."""
    _check_size(path)
    matching_sections(read_yaml(path), fully_qualified_name, path)


def check_parameter_files(argv: list[str], node_name: str) -> None:
    """check_parameter_file on every --params-file of the command line (ConfigError on the first refused)."""
    fully_qualified_name = node_fully_qualified_name(argv, node_name)
    for path in parameter_file_paths(argv):
        check_parameter_file(path, fully_qualified_name)


def unreadable_file_problem(argv: list[str]) -> str:
    """Why rcl could not take the --params-file arguments ('' if every file reads): the first file
    that is missing or is not valid YAML, named with line and column (rcl's own error says neither)."""
    for path in parameter_file_paths(argv):
        try:
            read_yaml(path)
        except ConfigError as err:
            return refusal_line(err)
    return ''


def refusal_line(err: ConfigError) -> str:
    """The refusal line of a parameter file (a ConfigError of check_parameter_file or read_yaml)."""
    if err.value is None:
        return f'cannot read the parameter file {err.field}: expected {err.allowed}'
    return f'the parameter file {err.field} has {err.value}: expected {err.allowed}'
