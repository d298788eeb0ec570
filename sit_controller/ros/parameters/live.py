"""Live parameter changes (`ros2 param set`, SetParametersAtomically), the policy of every node.

The controller's law parameters are validated as a whole by SitController.apply_parameters (all or
nothing); a node's own ones are refused when read-only; rclpy's own (use_sim_time, ...) and any name
outside the table are refused. The reason names the field.
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from rcl_interfaces.msg import SetParametersResult

from sit_controller.core.param_spec import ConfigError, ParamSpec
from sit_controller.core.parameters import SPECS
from sit_controller.ros.parameters import declaration
from sit_controller.ros.parameters.tables import CONTROLLER_NODE_PARAMETERS

NODE_SPECS = {spec.name: spec for spec in CONTROLLER_NODE_PARAMETERS}

# rclpy's own parameters of every node: fixed once the node runs (use_sim_time switches the clock the
# stale-state watchdog and the stamps are judged on: set live without a /clock it would read -1.8e9 s)
RCLPY_PARAMETERS = {'use_sim_time': 'the node clock (and the stale-state watchdog on it) is fixed for the node '
                                    'lifetime; restart with -p use_sim_time:=...',
                    'start_type_description_service': 'fixed by rclpy at start-up'}


def live_change_refusal(specs: Mapping[str, ParamSpec], name: str, value: Any) -> ConfigError | None:
    """Why a live set of `name` is refused (None: allowed): a read-only parameter of the table, one of
    rclpy's own (RCLPY_PARAMETERS), or a name outside the table. Type and range are checked by the caller."""
    spec = specs.get(name)
    if spec is None:
        reason = RCLPY_PARAMETERS.get(name, "a parameter of this node's table (see 'ros2 param list')")
        return ConfigError(name, value, f'no live change ({reason})')
    if spec.read_only:
        return ConfigError(name, value, f'no live change ({spec.read_only_reason})')
    return None


def refuse_live_changes(specs: Mapping[str, ParamSpec], parameters) -> SetParametersResult:
    """An on-set-parameters callback for a node none of whose parameters may change live: the first
    parameter's refusal (live_change_refusal), or success for an empty set."""
    for parameter in parameters:
        refusal = live_change_refusal(specs, parameter.name, parameter.value) or ConfigError(
            parameter.name, parameter.value, 'no live change (fixed for the node lifetime)')
        return SetParametersResult(successful=False, reason=str(refusal))
    return SetParametersResult(successful=True)


def apply(controller, parameters) -> tuple[SetParametersResult, dict, dict]:
    """The controller node's callback: (result, core changes applied to the controller, node changes
    for the caller to apply)."""
    core, node = {}, {}
    try:
        for parameter in parameters:
            name = parameter.name
            if name in SPECS:
                core[name] = declaration.from_ros(SPECS[name], parameter.value)
                continue
            refusal = live_change_refusal(NODE_SPECS, name, parameter.value)
            if refusal is not None:
                raise refusal
            node[name] = NODE_SPECS[name].coerce(declaration.from_ros(NODE_SPECS[name], parameter.value))
        if core:
            controller.apply_parameters(core)   # all or nothing
    except ConfigError as err:
        return SetParametersResult(successful=False, reason=str(err)), {}, {}
    return SetParametersResult(successful=True), core, node
