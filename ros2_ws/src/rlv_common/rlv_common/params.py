"""The one parameter schema: declared, documented, validated values.

Every table of the bench is a tuple of ``ParameterSpec`` rows: the nodes'
ROS parameters, the control laws' gains, the scenario's keys and, through
those, the campaign's key paths. ``validate_value`` checks one value against
its row; ``declare_and_read`` declares a node's rows with their descriptions
and reads them (from ``--params-file`` or ``-p``), raising
``ConfigurationError`` with a one-line message naming the parameter.

Bounds, choices and shape are keyword-only: ``ParameterSpec('integration_substeps', 1,
'RK4 sub-steps', minimum=1, maximum=10000)``. The type follows the default (or
``kind`` where the default is ``None``, "not set").
"""

from __future__ import annotations

import math
from dataclasses import KW_ONLY, dataclass
from typing import Any, Sequence

# rclpy is imported only where a node declares parameters: specs and their
# validation are importable by pure modules (the plant's parameter table, the laws).


def one_line(text: str) -> str:
    """``text`` as one printable line: a line break or control character a file put in a
    key or value it echoes is shown escaped (``\\r``), never breaking the one-line error."""
    return ''.join(char if char.isprintable() else repr(char)[1:-1] for char in text)


class ConfigurationError(ValueError):
    """A parameter, scenario or input file the node cannot run with; one line."""

    def __init__(self, message: object = ''):
        super().__init__(one_line(str(message)))


BOOL, INTEGER, DOUBLE, STRING, STRING_ARRAY, DOUBLE_ARRAY, MAPPING = (
    'bool', 'integer', 'double', 'string', 'string_array', 'double_array', 'mapping')
KINDS = (BOOL, INTEGER, DOUBLE, STRING, STRING_ARRAY, DOUBLE_ARRAY, MAPPING)


@dataclass(frozen=True)
class ParameterSpec:
    """One declared value: name, default (its type), description, then keyword-only rules.

    ``minimum`` / ``maximum`` are inclusive and apply to every element; ``length`` is the
    required length of a list; ``broadcast``: a single number stands for every element (a
    per-axis vector); ``allow_empty``: [] means "not set"; ``kind`` gives the type where
    the default is ``None`` (then ``None`` is a valid value: "not set").
    """

    name: str
    default: Any
    description: str
    _: KW_ONLY
    minimum: float | None = None
    maximum: float | None = None
    choices: Sequence[str] | None = None
    length: int | None = None
    broadcast: bool = False
    allow_empty: bool = False
    kind: str | None = None

    def __post_init__(self):
        if self.kind is not None and self.kind not in KINDS:
            raise ValueError(f'parameter {self.name!r}: kind must be one of {KINDS}')
        if self.default is None and self.kind is None:
            raise ValueError(f'parameter {self.name!r}: a default of None needs a kind')

    @property
    def type(self) -> str:
        """The ROS parameter type of this row (one of ``KINDS``)."""
        return self.kind or type_of(self.default)

    @property
    def numeric(self) -> bool:
        return self.type in (INTEGER, DOUBLE, DOUBLE_ARRAY)


def type_of(default: Any) -> str:
    """The parameter type a default stands for."""
    if isinstance(default, bool):
        return BOOL
    if isinstance(default, int):
        return INTEGER
    if isinstance(default, float):
        return DOUBLE
    if isinstance(default, str):
        return STRING
    if isinstance(default, dict):
        return MAPPING
    if isinstance(default, (list, tuple)):
        if all(isinstance(item, str) for item in default) and default:
            return STRING_ARRAY
        return DOUBLE_ARRAY
    raise TypeError(f'unsupported parameter default {default!r}')


def table(*specs: ParameterSpec) -> dict[str, ParameterSpec]:
    """Rows by name (a table keyed the way its users look values up)."""
    rows = {spec.name: spec for spec in specs}
    if len(rows) != len(specs):
        raise ValueError('a parameter table names a parameter twice')
    return rows


def defaults(specs) -> dict[str, Any]:
    """Every row's default, by name (``specs``: rows or a ``table``)."""
    rows = specs.values() if isinstance(specs, dict) else specs
    return {spec.name: spec.default for spec in rows}


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) or (
        type(value).__module__ == 'numpy' and hasattr(value, 'dtype')
        and value.dtype.kind in 'iuf' and getattr(value, 'ndim', 0) == 0)


def validate_value(spec: ParameterSpec, value: Any) -> Any:
    """Check one value against its spec; return it normalised (floats, lists)."""
    def fail(problem: str):
        raise ConfigurationError(f"parameter '{spec.name}': {problem}")

    expected = spec.type
    if value is None:
        if spec.default is None:
            return None
        fail('a value is required')
    if hasattr(value, 'tolist') and expected != MAPPING:
        value = value.tolist()     # numpy scalars and arrays
    if expected == DOUBLE_ARRAY:
        if spec.broadcast and _is_number(value) and spec.length:
            value = [value] * spec.length
        if not isinstance(value, (list, tuple)):
            fail(f'expected a list of numbers, got {value!r}')
        if not all(_is_number(item) for item in value):
            fail(f'expected a list of numbers, got {value!r}')
        value = [float(item) for item in value]
        if spec.length is not None and len(value) != spec.length and not (
                spec.allow_empty and not value):
            fail(f'expected {spec.length} values, got {len(value)}')
        numbers = value
    elif expected == DOUBLE:
        if not _is_number(value):
            fail(f'expected a number, got {value!r}')
        value = float(value)
        numbers = [value]
    elif expected == INTEGER:
        if not _is_number(value) or not float(value).is_integer():
            fail(f'expected an integer, got {value!r}')
        value = int(value)
        numbers = [value]
    elif expected == BOOL:
        if not isinstance(value, bool):
            fail(f'expected true or false, got {value!r}')
        numbers = []
    elif expected == MAPPING:
        if not isinstance(value, dict):
            fail(f'expected a mapping of parameters, got {value!r}')
        numbers = []
    else:
        numbers = []
        if expected == STRING and not isinstance(value, str):
            fail(f'expected a string, got {value!r}')
        if expected == STRING_ARRAY:
            if not isinstance(value, (list, tuple)) or not all(
                    isinstance(item, str) for item in value):
                fail(f'expected a list of strings, got {value!r}')
            value = list(value)
    allowed = f'allowed [{spec.minimum}, {spec.maximum}]'
    for number in numbers:
        if not math.isfinite(number):
            fail(f'value {number} is not finite ({allowed})')
        if spec.minimum is not None and number < spec.minimum:
            fail(f'value {number} is below the minimum {spec.minimum} ({allowed})')
        if spec.maximum is not None and number > spec.maximum:
            fail(f'value {number} is above the maximum {spec.maximum} ({allowed})')
    if spec.choices is not None and value not in spec.choices:
        fail(f'{value!r} is not one of {", ".join(spec.choices)}')
    return value


def validate_values(specs, values: dict, where: str = '') -> dict[str, Any]:
    """Every row of ``specs`` (rows or a table) validated: ``values`` over the defaults.

    An unknown name is an error naming it (a typo would be silent).
    """
    rows = table(*specs) if not isinstance(specs, dict) else specs
    prefix = f'{where}: ' if where else ''
    unknown = sorted(set(values) - set(rows))
    if unknown:
        raise ConfigurationError(f'{prefix}unknown parameter(s): {", ".join(unknown)}')
    result = {}
    for name, spec in rows.items():
        try:
            result[name] = validate_value(spec, values.get(name, spec.default))
        except ConfigurationError as error:
            raise ConfigurationError(f'{prefix}{error}') from None
    return result


# Every node process's executor (rlv_common.node_runtime.make_executor reads it).
EXECUTORS = ('events', 'single')
EXECUTOR = ParameterSpec('executor', 'events', "this process's executor: events (rclpy's "
                         'EventsExecutor, measured ~40 % faster per step) or single '
                         '(SingleThreadedExecutor)', choices=EXECUTORS)


def _describe(spec: ParameterSpec):
    from rcl_interfaces.msg import ParameterDescriptor
    constraints = []
    if spec.minimum is not None or spec.maximum is not None:
        constraints.append(f'range [{spec.minimum}, {spec.maximum}]')
    if spec.choices:
        constraints.append('one of ' + ', '.join(spec.choices))
    if spec.length:
        constraints.append(f'{spec.length} values' + (' (or one for all)' if spec.broadcast
                                                      else ''))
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
