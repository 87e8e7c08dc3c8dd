"""Declared, documented, validated ROS parameters (one helper for every node).

A node lists its parameters as ``ParameterSpec`` rows; ``declare_and_read``
declares each with its description, reads the value (from ``--params-file`` or
``-p``) and checks type, range and choices, raising ``ConfigurationError``
with a one-line message naming the parameter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

# rclpy is imported only where a node declares parameters: specs and their
# validation are importable by pure modules (the plant's parameter table).


class ConfigurationError(ValueError):
    """A parameter, scenario or input file the node cannot run with."""


@dataclass(frozen=True)
class ParameterSpec:
    name: str
    default: Any
    description: str
    minimum: float | None = None          # inclusive, applied to every element
    maximum: float | None = None
    choices: Sequence[str] | None = None
    length: int | None = None             # required length of a list value
    allow_empty: bool = False             # for list parameters: [] means "not set"


BOOL, INTEGER, DOUBLE, STRING, STRING_ARRAY, DOUBLE_ARRAY = (
    'bool', 'integer', 'double', 'string', 'string_array', 'double_array')


def type_of(default: Any) -> str:
    """The ROS parameter type a default stands for."""
    if isinstance(default, bool):
        return BOOL
    if isinstance(default, int):
        return INTEGER
    if isinstance(default, float):
        return DOUBLE
    if isinstance(default, str):
        return STRING
    if isinstance(default, (list, tuple)):
        if all(isinstance(item, str) for item in default) and default:
            return STRING_ARRAY
        return DOUBLE_ARRAY
    raise TypeError(f'unsupported parameter default {default!r}')


def validate_value(spec: ParameterSpec, value: Any) -> Any:
    """Check one value against its spec; return it normalised (floats, lists)."""
    def fail(problem: str):
        raise ConfigurationError(f"parameter '{spec.name}': {problem}")

    expected = type_of(spec.default)
    if expected == DOUBLE and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if expected == DOUBLE_ARRAY:
        if not isinstance(value, (list, tuple)) or isinstance(value, str):
            fail(f'expected a list of numbers, got {value!r}')
        try:
            value = [float(item) for item in value]
        except (TypeError, ValueError):
            fail(f'expected a list of numbers, got {value!r}')
        if spec.length is not None and len(value) != spec.length and not (
                spec.allow_empty and not value):
            fail(f'expected {spec.length} values, got {len(value)}')
        numbers = value
    elif expected == DOUBLE:
        if not isinstance(value, float):
            fail(f'expected a number, got {value!r}')
        numbers = [value]
    elif expected == INTEGER:
        if not isinstance(value, int) or isinstance(value, bool):
            fail(f'expected an integer, got {value!r}')
        numbers = [value]
    elif expected == BOOL:
        if not isinstance(value, bool):
            fail(f'expected true or false, got {value!r}')
        numbers = []
    else:
        numbers = []
        if expected == STRING and not isinstance(value, str):
            fail(f'expected a string, got {value!r}')
    for number in numbers:
        if not math.isfinite(number):
            fail(f'value {number} is not finite')
        if spec.minimum is not None and number < spec.minimum:
            fail(f'value {number} is below the minimum {spec.minimum}')
        if spec.maximum is not None and number > spec.maximum:
            fail(f'value {number} is above the maximum {spec.maximum}')
    if spec.choices is not None and value not in spec.choices:
        fail(f'{value!r} is not one of {", ".join(spec.choices)}')
    return value


def _describe(spec: ParameterSpec):
    from rcl_interfaces.msg import ParameterDescriptor
    constraints = []
    if spec.minimum is not None or spec.maximum is not None:
        constraints.append(f'range [{spec.minimum}, {spec.maximum}]')
    if spec.choices:
        constraints.append('one of ' + ', '.join(spec.choices))
    if spec.length:
        constraints.append(f'{spec.length} values')
    return ParameterDescriptor(name=spec.name, description=spec.description,
                               additional_constraints='; '.join(constraints),
                               dynamic_typing=True)


def declare_and_read(node, specs: Sequence[ParameterSpec]) -> dict[str, Any]:
    """Declare ``specs`` on ``node`` and return their validated values by name."""
    from rclpy.exceptions import InvalidParameterTypeException, ParameterException
    values = {}
    for spec in specs:
        try:
            parameter = node.declare_parameter(spec.name, spec.default, _describe(spec))
        except (InvalidParameterTypeException, ParameterException) as error:
            raise ConfigurationError(f"parameter '{spec.name}': {error}") from None
        values[spec.name] = validate_value(spec, parameter.value)
    return values


def reject_undeclared(node, allowed_prefixes: Sequence[str] = ('use_sim_time', 'qos_overrides')):
    """Fail on parameter-file entries that no spec declared (a typo would be silent)."""
    overrides = getattr(node, '_parameter_overrides', {})
    unknown = sorted(name for name in overrides
                     if not node.has_parameter(name)
                     and not name.startswith(tuple(allowed_prefixes)))
    if unknown:
        raise ConfigurationError(f'unknown parameter(s): {", ".join(unknown)}')
