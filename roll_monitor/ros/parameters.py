"""ROS 2 parameters generated from the parameter table (`roll_monitor.ros.node_config.ALL_SPECS`:
the engine's components, then the node's own settings).

Each `ParamSpec` becomes a statically typed parameter (type = the default's type) with a
`ParameterDescriptor`: the description, a `FloatingPointRange` / `IntegerRange` from
`minimum`/`maximum` (a missing bound is open: +-inf, or the int64 limit) and `read_only`
where a change needs a restart, so `ros2 param describe` tells the same story as the YAML.
"""

from __future__ import annotations

import math

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterTypeException, ParameterException
from rclpy.parameter import Parameter

from roll_monitor.core.config import ParameterError, ParamSpec

INT64_MAX = 2**63 - 1


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """The ROS descriptor of one table row (range only for numeric parameters)."""
    desc = ParameterDescriptor(description=spec.description, read_only=spec.read_only)
    kind = type(spec.default)
    if kind is float:
        desc.floating_point_range = [
            FloatingPointRange(
                from_value=-math.inf if spec.minimum is None else float(spec.minimum),
                to_value=math.inf if spec.maximum is None else float(spec.maximum),
                step=0.0,
            )
        ]
    elif kind is int and (spec.minimum is not None or spec.maximum is not None):
        desc.integer_range = [
            IntegerRange(
                from_value=-INT64_MAX if spec.minimum is None else int(spec.minimum),
                to_value=INT64_MAX if spec.maximum is None else int(spec.maximum),
                step=1,
            )
        ]
    return desc


def declare(node, specs: dict[str, ParamSpec]) -> dict:
    """Declare every spec on `node`; return the effective values (overrides applied), flat.

    An integer given for a decimal parameter is taken as that decimal, as analyze reads the same
    file; a value that does not fit (wrong type, out of range) raises ParameterError naming
    the parameter, so the node refuses to start with a clear reason.
    """
    overrides = getattr(node, "_parameter_overrides", {})  # see check_no_unknown
    values = {}
    for name, spec in specs.items():
        given = overrides.get(name)
        if given is not None and type(spec.default) is float and given.type_ == Parameter.Type.INTEGER:
            overrides[name] = Parameter(name, Parameter.Type.DOUBLE, float(given.value))  # `beam_m: 20` is 20.0
        try:
            values[name] = node.declare_parameter(name, spec.default, descriptor(spec)).value
        except ParameterException as error:
            wrong_type = isinstance(error, InvalidParameterTypeException)
            hint = f" (expected {type(spec.default).__name__})" if wrong_type else ""
            raise ParameterError(f"{name}: {str(error).removesuffix(f': {name}')}{hint}") from None
    return values


def check_no_unknown(node) -> None:
    """Refuse overrides (params file, -p) that name no declared parameter, as analyze does:
    a misspelt `ship.beem_m` must not silently leave the beam at 0.

    rclpy ignores such overrides and offers no public accessor, hence `_parameter_overrides`.
    """
    unknown = sorted(
        name
        for name in getattr(node, "_parameter_overrides", {})
        if not node.has_parameter(name) and not name.startswith("qos_overrides.")
    )
    if unknown:
        raise ParameterError(f"{', '.join(unknown)}: unknown parameter")


def floats_from_ints(specs: dict[str, ParamSpec]):
    """A pre-set-parameters callback: `ros2 param set ... ship.beam_m 58` means 58.0.

    ParamSpec.check accepts an int for a float parameter; ROS static typing would not.
    """

    def convert(parameters: list[Parameter]) -> list[Parameter]:
        return [
            Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
            if p.type_ == Parameter.Type.INTEGER and p.name in specs and type(specs[p.name].default) is float
            else p
            for p in parameters
        ]

    return convert
