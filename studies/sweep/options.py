"""The solver settings of a sweep: the keys, the values each takes, and what they build.

A setting maps keys to canonical values (JSON-ready, what a results table records). The
keys are the builder's own keywords (:data:`BUILDER`: ``material`` by name,
``mesh_size``, ``cohesive``, ``cohesive_factor``, ``elastic_zone``, ``mesh_options``)
and ``<item>.<field>`` for every field of every item of a scene
(:data:`fdem.scene.ITEMS`: ``platens.friction``, ``loading.speed``, ``stop.strain``
...). The kinds of value of an item's fields are the item's own
(:meth:`fdem.scene.Item.kinds`), so an option added to an item is a sweep key with no
change here.

An item a setting gives fields of is built from those fields, the others taking the
item's own defaults (those of :class:`fdem.Stop` are no limit at all); an item it gives
nothing of is the scene's default (for the stop, :data:`fdem.scene.DEFAULT_STOP`).
"""

from __future__ import annotations

import dataclasses
import difflib
import inspect
import json
import numbers
from collections.abc import Mapping

import numpy as np

import fdem
from fdem.scene import DEFAULT_STOP, ITEMS, MESH_SIZE, RENAMED, RENAMED_KEYWORDS

__all__ = ["BUILDER", "MATERIALS", "SOLVER_DEFAULTS", "SOLVER_OPTIONS", "canonical",
           "completed", "crush_settings", "expanded", "flattened", "grid_values",
           "unknown_key"]

#: Materials a sweep may name: the :class:`fdem.Rock` constants of :mod:`fdem`.
MATERIALS = {name: value for name, value in vars(fdem).items() if isinstance(value, fdem.Rock)}

#: Keywords of :func:`fdem.compression_scene` besides its items -> the kinds they take.
BUILDER: dict[str, tuple[str, ...]] = {
    "material": ("Rock",), "mesh_size": ("float",), "cohesive": ("bool",),
    "cohesive_factor": ("float", "None"), "elastic_zone": ("float",),
    "mesh_options": ("dict", "None"),
}
_ITEMS = {item.key: item for item in ITEMS}
#: Every key of a setting -> the kinds of value it takes.
SOLVER_OPTIONS: dict[str, tuple[str, ...]] = {
    **BUILDER,
    **{f"{item.key}.{name}": kinds for item in ITEMS for name, kinds in item.kinds().items()},
}
_NESTED = {"AdaptiveLoading": fdem.AdaptiveLoading}

_KIND_TEXT = {
    "float": "a number", "int": "an integer", "bool": "true or false", "str": "a string",
    "dict": "a table", "pair": "a list of two numbers", "list[str]": "a list of strings",
    "Rock": f"a material name ({', '.join(sorted(MATERIALS))})",
    **{kind: f"a table of fdem.{kind} fields "
             f"({', '.join(f.name for f in dataclasses.fields(cls))})"
       for kind, cls in _NESTED.items()},
}
_LISTS = ("pair", "list[str]")


def _kind_text(kinds: tuple[str, ...]) -> str:
    return " or ".join(_KIND_TEXT.get(k, k) for k in kinds if k != "None") or "None"


def _type_name(value) -> str:
    return {bool: "boolean", str: "string", dict: "table", list: "list"}.get(
        type(value), type(value).__name__)


def _as_kind(kind: str, value, where: str):
    """``(True, canonical value)`` if ``value`` is of ``kind``, else ``(False, None)``;
    raises :class:`fdem.InvalidInputError` for a value of the kind out of its domain."""
    is_bool = isinstance(value, bool | np.bool_)
    if kind == "float" and isinstance(value, numbers.Real) and not is_bool:
        return True, float(value)
    if kind == "int" and isinstance(value, numbers.Integral) and not is_bool:
        return True, int(value)
    if kind == "bool" and is_bool:
        return True, bool(value)
    if kind == "str" and isinstance(value, str):
        return True, value
    if kind == "None" and value is None:
        return True, None
    if kind == "pair" and isinstance(value, list | tuple) and len(value) == 2 and all(
            isinstance(v, numbers.Real) and not isinstance(v, bool) for v in value):
        return True, [float(v) for v in value]
    if kind == "list[str]" and isinstance(value, list | tuple) and all(
            isinstance(v, str) for v in value):
        return True, list(value)
    if kind == "dict" and isinstance(value, Mapping):
        return True, json.loads(json.dumps(dict(value)))
    if kind == "Rock":
        if isinstance(value, str) and value in MATERIALS:
            return True, value
        if isinstance(value, str):
            raise fdem.InvalidInputError(f"{where} = {value!r}: unknown material; allowed: "
                                         f"{', '.join(sorted(MATERIALS))}")
        names = [name for name, rock in MATERIALS.items() if rock == value]
        if names:
            return True, names[0]
        if isinstance(value, fdem.Rock):
            raise fdem.InvalidInputError(
                f"{where}: a sweep records its material by name, so it must be one of the "
                f"constants {', '.join(sorted(MATERIALS))} of fdem")
        return False, None
    if kind in _NESTED:
        cls = _NESTED[kind]
        if isinstance(value, cls):
            return True, dataclasses.asdict(value)
        if not isinstance(value, Mapping):
            return False, None
        fields = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(value) - set(fields))
        if unknown:
            raise fdem.InvalidInputError(f"{where}: unknown key {unknown[0]!r}; allowed: "
                                         f"{', '.join(fields)}")
        try:
            return True, dataclasses.asdict(cls(**value))
        except (TypeError, ValueError) as error:
            raise fdem.InvalidInputError(f"{where}: {error}") from None
    return False, None


def canonical(key: str, value, where: str):
    """The canonical value of ``value`` for ``key``, or :class:`fdem.InvalidInputError`."""
    for kind in SOLVER_OPTIONS[key]:
        ok, canonical_value = _as_kind(kind, value, where)
        if ok:
            return canonical_value
    raise fdem.InvalidInputError(
        f"{where} must be {_kind_text(SOLVER_OPTIONS[key])}, got {value!r} "
        f"({_type_name(value)})")


def unknown_key(key: str, where: str) -> fdem.InvalidInputError:
    """The error of a key that is not a setting: the new name of a renamed one."""
    flat = key.removeprefix("solver.")
    if flat in RENAMED:
        item, name = RENAMED[flat]
        return fdem.InvalidInputError(
            f"{where}: {flat!r} is now {name!r} of the [{item}] table ({item}.{name}); a "
            "sweep file has one table per item of a scene (fdem.scene.ITEMS)")
    if flat in RENAMED_KEYWORDS:
        keyword, _, takes = RENAMED_KEYWORDS[flat]
        return fdem.InvalidInputError(f"{where}: {flat!r} is now {keyword!r} of [solver]: "
                                      f"{takes}")
    if flat == "stop":
        return fdem.InvalidInputError(
            f"{where}: the stop is now a table of its own, [stop], with the fields of "
            "fdem.Stop (strain = 0.05, post_peak = 0.5, ...)")
    close = difflib.get_close_matches(key, SOLVER_OPTIONS, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return fdem.InvalidInputError(
        f"{where}: unknown solver option {key!r}{hint}; allowed: the keywords "
        f"{', '.join(BUILDER)} of [solver] and the fields of the tables "
        f"{', '.join(f'[{item.key}]' for item in ITEMS)} (fdem.scene.ITEMS)")


def _whole_item(key: str, value, where: str) -> dict:
    """The canonical description of a whole item given as an item or a table of fields."""
    item = _ITEMS[key]
    try:
        built = value if isinstance(value, item) else item.from_description(value)
    except (TypeError, ValueError) as error:
        raise fdem.InvalidInputError(f"{where}: {error}") from None
    return json.loads(json.dumps(built.describe()))


def grid_values(key: str, value, where: str) -> tuple:
    """The values of one key: several for a grid (a list), else one. An item's key
    (``stop``) takes whole items (tables of fields, or the items), a list of them a grid."""
    if key in _ITEMS:
        values = value if isinstance(value, list | tuple) else [value]
        if not values:
            raise fdem.InvalidInputError(f"{where} is an empty list: a grid needs at least "
                                         "one value")
        return tuple(_whole_item(key, v, f"{where}[{i}]" if len(values) > 1 else where)
                     for i, v in enumerate(values))
    if key not in SOLVER_OPTIONS:
        raise unknown_key(key, where)
    listy = any(kind in _LISTS for kind in SOLVER_OPTIONS[key])
    grid = isinstance(value, list | tuple) and (
        not listy or (len(value) > 0 and all(isinstance(v, list | tuple) for v in value)))
    if not grid:
        return (canonical(key, value, where),)
    if not value:
        raise fdem.InvalidInputError(f"{where} is an empty list: a grid needs at least one "
                                     "value")
    return tuple(canonical(key, v, f"{where}[{i}]") for i, v in enumerate(value))


def flattened(solver: Mapping, where: str = "solver") -> list[tuple[str, object]]:
    """``(key, value)`` of a solver mapping whose items may be nested tables of fields
    (``{"platens": {"friction": 0.5}}`` is ``platens.friction``), in the order given; an
    item given whole (an :class:`fdem.scene.Item`, or a list of them or of tables: a grid
    of whole items) stays under the item's key."""
    out = []
    for key, value in solver.items():
        if key in _ITEMS and isinstance(value, Mapping):
            out.extend((f"{key}.{name}", v) for name, v in value.items())
        else:
            out.append((key, value))
    return out


def expanded(setting: Mapping) -> dict:
    """A setting with each whole item (under its key) spread into its ``<item>.<field>``
    keys, in place."""
    out = {}
    for key, value in setting.items():
        if key in _ITEMS:
            out.update({f"{key}.{name}": v for name, v in value.items()})
        else:
            out[key] = value
    return out


def _builder_default(key: str):
    default = inspect.signature(fdem.compression_scene).parameters[key].default
    if key == "mesh_size" and default is None:
        default = MESH_SIZE  # a sweep's particles are contours, meshed at fdem's size
    return canonical(key, default, f"default of {key}")


#: The canonical default of every key (what a case runs with if its setting lacks it).
SOLVER_DEFAULTS = {
    **{key: _builder_default(key) for key in BUILDER},
    **{f"{item.key}.{name}": value for item in ITEMS
       for name, value in (DEFAULT_STOP if item.key == "stop" else item()).describe().items()},
}


def crush_settings(settings: Mapping) -> dict:
    """Keyword arguments of :func:`fdem.crush` from a canonical setting."""
    options, items = {}, {}
    for key, value in settings.items():
        item, dot, name = key.partition(".")
        if dot:
            if key not in SOLVER_OPTIONS:
                raise unknown_key(key, "setting")
            items.setdefault(item, {})[name] = value
        elif key in BUILDER:
            options[key] = value
        else:
            raise unknown_key(key, "setting")
    if "material" in options:
        if options["material"] not in MATERIALS:
            raise fdem.InvalidInputError(
                f"material {options['material']!r} is not a material of fdem; allowed: "
                f"{', '.join(sorted(MATERIALS))}")
        options["material"] = MATERIALS[options["material"]]
    for key, fields in items.items():
        options[key] = _ITEMS[key].from_description(fields)
    return options


def completed(settings: Mapping) -> dict:
    """Every key with the value a case of the canonical ``settings`` runs with: an item
    the setting gives fields of is built from them (its own defaults for the others), any
    other item and keyword is the default."""
    items = {key.partition(".")[0] for key in settings if "." in key}
    out = {key: value for key, value in SOLVER_DEFAULTS.items()
           if key.partition(".")[0] not in items}
    built = crush_settings({key: value for key, value in settings.items() if "." in key})
    for key in items:
        out.update({f"{key}.{name}": value for name, value in built[key].describe().items()})
    out.update({key: value for key, value in settings.items() if "." not in key})
    return out
