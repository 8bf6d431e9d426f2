"""What every item of a scene is: a frozen dataclass of options that checks, describes and
reads itself (:class:`Item`), and the checks its fields use."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import ClassVar

import numpy as np

from ..errors import InvalidInputError
from ..loading import AdaptiveLoading

__all__ = ["Item", "option"]


def _number(name: str, value) -> float:
    if isinstance(value, bool | np.bool_):
        raise InvalidInputError(f"{name} must be a number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be a number, got {value!r}") from None


def _finite(name: str, value, *, positive: bool = False, nonnegative: bool = False) -> float:
    value = _number(name, value)
    if not math.isfinite(value) or (positive and value <= 0) or (nonnegative and value < 0):
        kind = "positive" if positive else "non-negative" if nonnegative else "finite"
        raise InvalidInputError(f"{name} must be a {kind} finite number, got {value!r}")
    return value


def _choice(name: str, value, allowed: tuple[str, ...]) -> str:
    if value not in allowed:
        raise InvalidInputError(f"{name} must be one of {', '.join(map(repr, allowed))}, "
                                f"got {value!r}")
    return value


def _flag(name: str, value) -> bool:
    if not isinstance(value, bool | np.bool_):
        raise InvalidInputError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def option(default, *kinds: str):
    """A field of an item: its default and the kinds of value it takes ("float", "int",
    "bool", "str", "None", "list[str]", "pair" for two numbers, or the name of a nested
    dataclass, "AdaptiveLoading"), which the sweep file reads as its schema."""
    return dataclasses.field(default=default, metadata={"kinds": kinds})


class Item:
    """Base of the scene's items (frozen dataclasses).

    ``key`` names the item in a scene's description, in result files and in a sweep file
    (its table).
    """

    key: ClassVar[str]

    def _set(self, name: str, value) -> None:
        object.__setattr__(self, name, value)

    def _label(self, name: str) -> str:
        return f"{type(self).__name__}.{name}"

    @classmethod
    def kinds(cls) -> dict[str, tuple[str, ...]]:
        """Field name -> the kinds of value it takes (:func:`option`)."""
        return {f.name: f.metadata["kinds"] for f in dataclasses.fields(cls)}

    def describe(self) -> dict:
        """JSON-ready fields: tuples as lists, a nested dataclass as its table."""
        out = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if dataclasses.is_dataclass(value):
                value = dataclasses.asdict(value)
            elif isinstance(value, tuple):
                value = list(value)
            out[f.name] = value
        return out

    @classmethod
    def from_description(cls, data: Mapping) -> Item:
        """The item of :meth:`describe`'s table (missing fields take their defaults);
        refuses a key that is not a field, naming the fields."""
        if not isinstance(data, Mapping):
            raise InvalidInputError(f"{cls.__name__} must be given as a table of its fields "
                                    f"({', '.join(cls.kinds())}), got {data!r}")
        kinds = cls.kinds()
        unknown = sorted(set(data) - set(kinds))
        if unknown:
            raise InvalidInputError(f"{cls.__name__}: unknown field {unknown[0]!r}; allowed: "
                                    f"{', '.join(kinds)}")
        values = {}
        for name, value in data.items():
            if "AdaptiveLoading" in kinds[name] and isinstance(value, Mapping):
                unknown = sorted(set(value) - {f.name for f in
                                               dataclasses.fields(AdaptiveLoading)})
                if unknown:
                    raise InvalidInputError(f"{cls.__name__}.{name}: unknown field "
                                            f"{unknown[0]!r} of fdem.AdaptiveLoading")
                value = AdaptiveLoading(**value)
            elif isinstance(value, list):
                value = tuple(value)
            values[name] = value
        return cls(**values)

    def replace(self, **changes) -> Item:
        """A copy with ``changes`` (checked as a new item)."""
        return dataclasses.replace(self, **changes)
