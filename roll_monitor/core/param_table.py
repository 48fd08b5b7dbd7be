"""The parameter table's machinery: one `ParamSpec` per parameter (default, which fixes its type,
description, range, restart needed), built from the fields of a frozen `Section` dataclass
declared with `param(...)`; roll_monitor.core.config declares the engine's sections with it and
roll_monitor.ros.node_config the node's."""

from __future__ import annotations

import math
from dataclasses import MISSING, Field, dataclass, field, fields
from typing import Any, ClassVar


class ParameterError(ValueError):
    """A parameter value or file that cannot be used; the message says why."""


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: `default` fixes its type (float, int, bool or str)."""

    name: str
    default: float | int | bool | str
    description: str
    minimum: float | None = None
    maximum: float | None = None
    read_only: bool = False

    def check(self, value):
        """Return `value` converted to this parameter's type, or raise ParameterError."""
        kind = type(self.default)
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            try:
                value = float(value)
            except OverflowError:
                raise ParameterError(f"{self.name}: {str(value)[:12]}… is too large") from None
        if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
            raise ParameterError(f"{self.name}: expected {kind.__name__}, got {type(value).__name__} {value!r}")
        if kind in (float, int) and isinstance(value, (int, float)):
            if not math.isfinite(value):
                raise ParameterError(f"{self.name}: must be a finite number, got {value!r}")
            if self.minimum is not None and value < self.minimum:
                raise ParameterError(f"{self.name}: {value} is below the minimum {self.minimum}")
            if self.maximum is not None and value > self.maximum:
                raise ParameterError(f"{self.name}: {value} is above the maximum {self.maximum}")
        return value


def param(
    default, description: str, minimum: float | None = None, maximum: float | None = None, read_only: bool = False
):
    """A config field: its default (which fixes the type), description, range, and whether a
    change needs a restart (`read_only`, a ROS descriptor flag)."""
    return field(
        default=default,
        metadata={"description": description, "minimum": minimum, "maximum": maximum, "read_only": read_only},
    )


class Section:
    """Base of the component configs: `SECTION` names the params-file section of the fields."""

    SECTION: ClassVar[str]
    __dataclass_fields__: ClassVar[dict[str, Field[Any]]]  # every component is a dataclass

    @classmethod
    def specs(cls) -> dict[str, ParamSpec]:
        """The table rows of this component, `section.field` -> ParamSpec."""
        specs = {}
        for f in fields(cls):
            if f.default is MISSING:
                raise TypeError(f"{cls.__name__}.{f.name}: a config field needs a default (see `param`)")
            name = f"{cls.SECTION}.{f.name}"
            specs[name] = ParamSpec(
                name,
                f.default,
                f.metadata["description"],
                f.metadata["minimum"],
                f.metadata["maximum"],
                f.metadata["read_only"],
            )
        return specs

    @classmethod
    def from_flat(cls, values: dict):
        """This component's config from flat parameters (missing names take the defaults)."""
        return cls(**{f.name: values[name] for f in fields(cls) if (name := f"{cls.SECTION}.{f.name}") in values})
