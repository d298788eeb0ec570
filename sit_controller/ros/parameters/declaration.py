"""Declaring and reading ParamSpecs on a node: descriptors built from each spec, overrides checked.

The controller's law parameters live in `sit_controller.core.parameters.PARAMETERS`, the nodes' wiring
in `ros.parameters.tables`, the bridge's in `sim_bridge.params`; all are `ParamSpec`s, so every
validation message reads the same way, and this module declares and reads any of them.

ROS 2 cannot express a range on an array parameter (FloatingPointRange applies to scalars), so
array ranges are stated in the description and enforced by `ParamSpec.coerce` (ConfigError).
Every parameter has a value, so `ros2 param get` / `ros2 param dump` (one GetParameters call for all
names, answered with nothing if any of them is unset) see them all. An empty array (an empty default,
or `[]` in a parameter file, which rcl reads as "not set") is given its typed empty value: `[]`
means "not set" to the core (e.g. reference.start_rad: the measured position at arming).
"""
from __future__ import annotations

import difflib
from collections.abc import Iterable, Mapping
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rcl_interfaces.srv import ListParameters
from rclpy.parameter import Parameter

from sit_controller.core.param_spec import ConfigError, ParamSpec
from sit_controller.core.params_file import parameters_document

_ROS_TYPES = {
    'double': ParameterType.PARAMETER_DOUBLE,
    'double_array': ParameterType.PARAMETER_DOUBLE_ARRAY,
    'integer': ParameterType.PARAMETER_INTEGER,
    'integer_array': ParameterType.PARAMETER_INTEGER_ARRAY,
    'string': ParameterType.PARAMETER_STRING,
    'string_array': ParameterType.PARAMETER_STRING_ARRAY,
    'bool': ParameterType.PARAMETER_BOOL,
}


def descriptor(spec: ParamSpec, read_only: bool | None = None) -> ParameterDescriptor:
    """The ParameterDescriptor of a spec: type, description (with units and allowed values), range
    for scalars (arrays state theirs in the description), read_only (default: the spec's) with the reason."""
    description = spec.description
    if spec.kind.endswith('_array') and (spec.low is not None or spec.high is not None):
        description += f' [each element in [{spec.low}, {spec.high}]]'
    d = ParameterDescriptor(name=spec.name, type=_ROS_TYPES[spec.kind], description=description,
                            read_only=spec.read_only if read_only is None else read_only)
    constraints = [f'allowed: {spec.allowed()}']
    if spec.read_only:
        constraints.append(f'read-only: {spec.read_only_reason}')
    d.additional_constraints = '; '.join(constraints)
    if spec.kind == 'double' and spec.low is not None and spec.high is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(spec.low), to_value=float(spec.high))]
    elif spec.kind == 'integer' and spec.low is not None and spec.high is not None:
        d.integer_range = [IntegerRange(from_value=int(spec.low), to_value=int(spec.high), step=1)]
    return d


def parameter_overrides(node) -> dict[str, Parameter]:
    """{name: Parameter} of the node's overrides (--params-file, -p, the constructor's).

    rclpy (7.1) keeps them in the private `Node._parameter_overrides` and has no public getter; this
    is the one place that reads it (declare_parameter consults it the same way)."""
    return getattr(node, '_parameter_overrides', {})


def declared_names(node) -> list[str]:
    """Every parameter declared on the node (rclpy's own included)."""
    return list(node.list_parameters([], ListParameters.Request.DEPTH_RECURSIVE).names)


def _declare_one(node, spec: ParamSpec) -> Parameter:
    """declare_parameter of one spec; an array left unset gets its typed empty value.

    rclpy infers a value's type, and [] has none (it would become a byte array): such an array is
    declared by its type, writable, then set to the typed [] and given its read-only descriptor."""
    if not (spec.kind.endswith('_array') and len(spec.default) == 0):
        default = list(spec.default) if spec.kind.endswith('_array') else spec.default
        return node.declare_parameter(spec.name, default, descriptor(spec))
    ros_type = Parameter.Type(_ROS_TYPES[spec.kind])
    parameter = node.declare_parameter(spec.name, ros_type, descriptor(spec, read_only=False))
    if parameter.type_ == Parameter.Type.NOT_SET:
        result = node.set_parameters([Parameter(spec.name, ros_type, [])])[0]
        if not result.successful:
            raise ValueError(result.reason)
    if spec.read_only:
        node.set_descriptor(spec.name, descriptor(spec))
    return node.get_parameter(spec.name)


def declare(node, specs: Iterable[ParamSpec]) -> None:
    """Declare every spec on the node (a --params-file override wins over the default); an array left
    unset (empty default, or `[]` in the file) gets its typed empty value.

    Raises ConfigError naming the parameter when an override has the wrong type or is out of the
    declared range (rclpy's exceptions carry no allowed set).
    """
    for spec in specs:
        try:
            _declare_one(node, spec)
        except Exception as err:  # rclpy: InvalidParameterTypeException / InvalidParameterValueException
            override = parameter_overrides(node).get(spec.name)
            value = override.value if override is not None else spec.default
            raise ConfigError(spec.name, value, f'{spec.allowed()} ({type(err).__name__})') from err


def from_ros(spec: ParamSpec, value: Any) -> Any:
    """A parameter value as the spec expects it (unset or empty arrays -> the empty list)."""
    if value is None:
        return [] if spec.kind.endswith('_array') else spec.default
    if spec.kind.endswith('_array'):
        return list(value)
    return value


def read(node, specs: Iterable[ParamSpec]) -> dict[str, Any]:
    """{name: value} of the declared specs, validated by ParamSpec.coerce (raises ConfigError)."""
    values = {}
    for spec in specs:
        parameter = node.get_parameter_or(spec.name, None)
        raw = from_ros(spec, None if parameter is None else parameter.value)
        values[spec.name] = spec.coerce(raw)
    return values


def check_no_unknown_parameters(node) -> None:
    """Refuse parameter overrides (--params-file, -p) naming no declared parameter: rclpy ignores
    them silently, so a typo ('gains.rhoo') would run with the default. ConfigError names the
    closest declared name. Call after declaring every parameter."""
    declared = sorted(declared_names(node))
    for name, parameter in sorted(parameter_overrides(node).items()):
        if name in declared or name.startswith('qos_overrides.'):
            continue
        close = difflib.get_close_matches(name, declared, n=1)
        hint = f"did you mean '{close[0]}'?" if close else f"see 'ros2 param list /{node.get_name()}'"
        raise ConfigError(name, parameter.value, f'a declared parameter name ({hint})')


def ros_parameters_document(node_name: str, flat: Mapping[str, Any]) -> dict:
    """The --params-file document of flat dotted parameters (core.params_file.parameters_document) without
    the empty arrays: a ROS parameter file cannot type them (the nodes' defaults are empty)."""
    def empty(value) -> bool:
        return not isinstance(value, str) and hasattr(value, '__len__') and len(value) == 0
    return parameters_document(node_name, {name: value for name, value in flat.items() if not empty(value)})
