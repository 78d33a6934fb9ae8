"""FMU parameters declared in one place: name, FMI type, default, unit and description.

Two ways to write the one place, both read by ``ComponentSlave.declare_parameters``:

- a table ``{name: Param(kind, default, unit, text)}`` (the identifier's ``PARAMETERS``);
- a dataclass whose fields are made with :func:`param`: the field is the parameter (its
  name, with an optional prefix, is the FMI name; its annotation gives the FMI type; its
  default is the start value) and :func:`parameters_of` turns the class into such a table.
  :func:`config_from` builds the dataclass back from the FMU's values, so a law's
  configuration, its validation and its FMU parameters never list the fields twice.

Pure Python (no pythonfmu): model modules import it to declare their fields.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any, NamedTuple, TypeVar

KINDS = {"float": "Real", "int": "Integer", "bool": "Boolean"}
"""FMI type of a field by its annotation."""

T = TypeVar("T")


class Param(NamedTuple):
    """One FMU parameter: FMI type (Real, Integer, Boolean), default, unit (Real only, a key
    of ``fmi.UNITS``) and description."""

    kind: str
    default: Any
    unit: str | None
    text: str


def param(default: Any = dataclasses.MISSING, unit: str | None = None, text: str = "", *,
          default_factory: Callable[[], Any] | Any = dataclasses.MISSING) -> Any:
    """A dataclass field that is also an FMU parameter with ``unit`` and description ``text``
    (Real fields need a unit; Integer and Boolean fields have none)."""
    if not text:
        raise ValueError("a parameter needs a description")
    metadata = {"unit": unit, "text": text}
    if default_factory is not dataclasses.MISSING:
        return dataclasses.field(default_factory=default_factory, metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


def _kind(field: dataclasses.Field, cls: type) -> str:
    annotation = field.type if isinstance(field.type, str) else getattr(field.type, "__name__", "")
    kind = KINDS.get(annotation)
    if kind is None:
        raise TypeError(f"{cls.__name__}.{field.name}: annotation {annotation!r} is not float, int or bool")
    return kind


def _default(field: dataclasses.Field) -> Any:
    if field.default is not dataclasses.MISSING:
        return field.default
    if field.default_factory is not dataclasses.MISSING:
        return field.default_factory()
    raise TypeError(f"parameter field {field.name!r} has no default")


def parameter_fields(cls: type) -> list[dataclasses.Field]:
    """The fields of dataclass ``cls`` made with :func:`param` (others are not parameters)."""
    return [f for f in dataclasses.fields(cls) if "text" in f.metadata]


def parameters_of(cls: type, prefix: str = "", text_prefix: str = "",
                  defaults: Any | None = None) -> dict[str, Param]:
    """The parameter table of dataclass ``cls``: FMI name ``prefix + field name``, description
    ``text_prefix + text``; start values from ``defaults`` (an instance) or the field defaults."""
    table = {}
    for f in parameter_fields(cls):
        default = getattr(defaults, f.name) if defaults is not None else _default(f)
        table[prefix + f.name] = Param(_kind(f, cls), default, f.metadata["unit"], text_prefix + f.metadata["text"])
    return table


def config_from(cls: type[T], values: Mapping[str, Any], prefix: str = "", **fixed: Any) -> T:
    """An instance of dataclass ``cls`` from ``values`` keyed by ``prefix + field name``
    (e.g. an FMU's ``__dict__``); ``fixed`` gives fields that are not parameters."""
    kwargs = {f.name: values[prefix + f.name] for f in parameter_fields(cls)}
    kwargs.update(fixed)
    return cls(**kwargs)
