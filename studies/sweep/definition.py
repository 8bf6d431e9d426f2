"""What a sweep is: target groups x particles per group x solver settings, and its file."""

from __future__ import annotations

import dataclasses
import difflib
import itertools
import math
import numbers
import re
import warnings
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import fdem
import shapes
from shapes.table2 import DESIGN, PARTICLES_PER_GROUP, TargetGroup, check_design, table2_groups

from .options import (
    BUILDER,
    SOLVER_DEFAULTS,
    _type_name,
    completed,
    crush_settings,
    expanded,
    flattened,
    grid_values,
    unknown_key,
)

__all__ = ["FORMAT", "VERSION", "Case", "Sweep", "load_sweep", "table2_sweep"]

FORMAT = "fdem-particles.sweep"
#: Version of a sweep's description (``sweep.json``): 2 has one key per item field
#: (``platens.friction``); a folder of version 1 (flat keys) is read, not resumed.
VERSION = 2
_GROUP_NAME = re.compile(r"[A-Za-z0-9._=+-]+")
#: The tables of a sweep file besides the items' ([platens], [stop] ...).
_TOP_KEYS = ("n", "tolerance", "reading", "design", "groups", "solver")
_ITEM_KEYS = tuple(item.key for item in fdem.scene.ITEMS)

_GROUP_KEYS = ("name", "EI", "Rd", "Rg", "seed")


def _group(item, where: str, table2: Mapping[str, TargetGroup]) -> TargetGroup:
    """The group ``item`` names or defines; ``table2`` the Table 2 groups by name, of the
    sweep's design and reading."""
    if isinstance(item, TargetGroup):
        own = table2.get(item.name)
        if item.design and (own is None or item.design != own.design
                            or item.targets != own.targets):
            design = next(iter(table2.values())).design
            raise fdem.InvalidInputError(
                f"{where} ({item.name}) is a group of the Table 2 design {item.design!r} "
                f"with targets {item.targets}, not one of the sweep's design {design!r} "
                "under its roughness reading: name the group instead")
        group = item
    elif isinstance(item, str):
        if item not in table2:
            raise fdem.InvalidInputError(
                f"{where} = {item!r} is not a Table 2 group; allowed names: "
                f"{', '.join(table2)} (or a table with name, EI, Rd, "
                "Rg and optionally seed)")
        group = table2[item]
    elif isinstance(item, Mapping):
        unknown = sorted(set(item) - set(_GROUP_KEYS))
        if unknown:
            raise fdem.InvalidInputError(f"{where}: unknown key {unknown[0]!r}; allowed: "
                             f"{', '.join(_GROUP_KEYS)}")
        missing = [k for k in _GROUP_KEYS[:4] if k not in item]
        if missing:
            raise fdem.InvalidInputError(
                f"{where}: missing {', '.join(missing)} (a group needs name, EI, "
                "Rd, Rg; seed is optional)")
        if not isinstance(item["name"], str):
            raise fdem.InvalidInputError(f"{where}.name must be a string, got {item['name']!r}")
        for key in ("EI", "Rd", "Rg"):
            value = item[key]
            if not isinstance(value, numbers.Real) or isinstance(value, bool):
                raise fdem.InvalidInputError(f"{where}.{key} must be a number, got {value!r} "
                                 f"({_type_name(value)})")
        seed = item.get("seed", shapes.seed_from_name(item["name"]))
        if not isinstance(seed, numbers.Integral) or isinstance(seed, bool) or seed < 0:
            raise fdem.InvalidInputError(f"{where}.seed must be an integer >= 0, got {seed!r}")
        group = TargetGroup(item["name"], float(item["EI"]), float(item["Rd"]),
                            float(item["Rg"]), int(seed))
    else:
        raise fdem.InvalidInputError(
            f"{where} must be a Table 2 group name or a table, got {item!r}")
    if not _GROUP_NAME.fullmatch(group.name):
        raise fdem.InvalidInputError(
            f"{where}: group name {group.name!r} may hold only letters, digits "
            "and . _ = + - (it names files and case ids)")
    try:
        shapes.control_amplitudes(group.EI, group.Rd, group.Rg)
    except ValueError as error:
        raise fdem.InvalidInputError(f"{where} ({group.name}): {error}") from None
    return group


def _file_stem(name: str) -> str:
    return name.replace("=", "_").replace("/", "_")


@dataclasses.dataclass(frozen=True)
class Case:
    """One particle of one group crushed with one solver setting.

    Attributes
    ----------
    case_id : str
        ``<group>/s<setting>/<particle>``, e.g. ``Rd=0.7/s0/003``.
    group : TargetGroup
    particle : int
        Index in the group's library.
    setting : int
        Index of the solver setting in :meth:`Sweep.settings`.
    settings : tuple of (str, value)
        The solver keys the sweep gives (:mod:`studies.sweep.options`), canonical
        (``material`` by name).
    """

    case_id: str
    group: TargetGroup
    particle: int
    setting: int
    settings: tuple

    @property
    def options(self) -> dict:
        """Keyword arguments of :func:`fdem.crush` for this case."""
        return crush_settings(dict(self.settings))

    @property
    def solver(self) -> dict:
        """Every solver key with the value the case runs with, defaults included (an item
        the setting gives fields of takes the item's own defaults for the others)."""
        return completed(dict(self.settings))

    @property
    def file_name(self) -> str:
        """Name of the result file in ``results/``."""
        return _file_stem(self.case_id) + ".npz"


@dataclasses.dataclass(frozen=True)
class Sweep:
    """A grid of target groups x particles per group x solver settings.

    Parameters
    ----------
    groups : sequence of TargetGroup or str, or "table2"
        Target groups; a string names a Table 2 group of ``design``; "table2" (the
        default) is all nine.
    n : int
        Particles per group (one library of ``n`` per group).
    solver : mapping
        Solver keys (:mod:`studies.sweep.options`): keywords of
        :func:`fdem.compression_scene` and ``<item>.<field>``, or an item's table of
        fields (``{"platens": {"friction": 0.5}}``); a list is a grid of values (see
        :mod:`studies.sweep`). Normalised to a tuple of ``(key, values)`` pairs.
    tolerance : float
        Tolerance of the libraries (eq 25).
    reading : str
        The roughness reading of the libraries (:data:`shapes.ROUGHNESS_READINGS`).
    design : str
        The Table 2 design (:data:`shapes.DESIGNS`): the baseline of the indices a named
        group does not vary, under ``reading``. Groups given as tables are unaffected.

    Examples
    --------
    >>> sweep = Sweep(groups=["Rd=0.5", "Rd=0.9"], n=2,
    ...               solver={"mesh_size": 5e-3, "platens.friction": [0.0, 0.5]})
    >>> [case.case_id for case in sweep.cases()][:3]
    ['Rd=0.5/s0/000', 'Rd=0.5/s0/001', 'Rd=0.5/s1/000']
    >>> sweep.n_cases
    8
    """

    groups: Any = "table2"
    n: int = PARTICLES_PER_GROUP
    solver: Any = ()
    tolerance: float = 0.05
    reading: str = shapes.ROUGHNESS_READING
    design: str = DESIGN

    def __post_init__(self) -> None:
        try:
            shapes.indices.check_reading(self.reading)
            check_design(self.design)
        except shapes.InvalidInputError as error:
            raise fdem.InvalidInputError(str(error)) from None
        table2 = {g.name: g for g in table2_groups(self.design, self.reading)}
        groups = self.groups
        if isinstance(groups, str) and groups == "table2":
            groups = tuple(table2.values())
        if isinstance(groups, str | Mapping | TargetGroup):
            groups = [groups]
        try:
            groups = tuple(_group(g, f"groups[{i}]", table2) for i, g in enumerate(groups))
        except TypeError:
            raise fdem.InvalidInputError(f"groups must be a list of group names or tables, got "
                             f"{self.groups!r}") from None
        if not groups:
            raise fdem.InvalidInputError("groups is empty: a sweep needs at least one target group")
        names = [_file_stem(g.name) for g in groups]
        duplicated = sorted({name for name in names if names.count(name) > 1})
        if duplicated:
            raise fdem.InvalidInputError(
                f"groups: the names {duplicated} occur more than once (after "
                "'=' is read as '_' in file names)")
        object.__setattr__(self, "groups", groups)
        n = self.n
        if not isinstance(n, numbers.Integral) or isinstance(n, bool) or n < 1:
            raise fdem.InvalidInputError(
                f"n must be an integer >= 1 (particles per group), got {n!r}")
        object.__setattr__(self, "n", int(n))
        tolerance = self.tolerance
        if (not isinstance(tolerance, numbers.Real) or isinstance(tolerance, bool)
                or not 0.0 < tolerance < 1.0):
            raise fdem.InvalidInputError(f"tolerance must be a number in (0, 1), got {tolerance!r}")
        object.__setattr__(self, "tolerance", float(tolerance))
        solver = self.solver
        if isinstance(solver, Mapping):
            items = flattened(solver)
        else:
            try:
                items = [(key, values) for key, values in solver]
            except (TypeError, ValueError):
                raise fdem.InvalidInputError(
                    f"solver must be a table of solver keys (keywords of "
                    f"fdem.compression_scene and <item>.<field>), got {solver!r}") from None
            # already normalised pairs (key, values): each values tuple is one grid
            items = [(key, list(values) if isinstance(values, tuple) else values)
                     for key, values in items]
        keys = [key for key, _ in items]
        twice = sorted({key for key in keys if keys.count(key) > 1})
        if twice:
            raise fdem.InvalidInputError(f"solver: {twice[0]!r} is given more than once")
        both = sorted({key.partition(".")[0] for key in keys if "." in key} & set(keys))
        if both:
            raise fdem.InvalidInputError(
                f"solver: the item {both[0]!r} is given whole and by fields "
                f"({both[0]}.<field>): give one or the other")
        normalised = tuple((key, grid_values(key, value, _where(key)))
                           for key, value in items)
        object.__setattr__(self, "solver", normalised)
        for i, setting in enumerate(self.settings()):
            # the items of every setting, checked as a scene would check them
            try:
                crush_settings(setting)
            except fdem.InvalidInputError as error:
                raise fdem.InvalidInputError(
                    f"solver setting {i} ({setting or 'the defaults'}): {error}") from None

    @classmethod
    def from_mapping(cls, data: Mapping, source: str = "sweep") -> Sweep:
        """A sweep from the tables of a sweep file (see the module docstring)."""
        allowed = (*_TOP_KEYS, *_ITEM_KEYS)
        if not isinstance(data, Mapping):
            raise fdem.InvalidInputError(f"{source}: a sweep is a table, got {data!r}")
        unknown = sorted(set(data) - set(allowed))
        if unknown:
            close = difflib.get_close_matches(unknown[0], allowed, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise fdem.InvalidInputError(f"{source}: unknown key {unknown[0]!r}{hint}; allowed: "
                             f"{', '.join(allowed)}")
        solver = {}
        for key, table in data.items():
            if key != "solver" and key not in _ITEM_KEYS:
                continue
            if key != "solver" and isinstance(table, list):
                solver[key] = table  # [[stop]] tables: a grid of whole items
                continue
            if not isinstance(table, Mapping):
                raise fdem.InvalidInputError(
                    f"{source}: {key} must be a table ([{key}]), got {table!r}")
            for name, value in table.items():
                if key == "solver" and name in _ITEM_KEYS:
                    solver[name] = value  # an item given whole (stop = {...}), or a grid
                elif key == "solver":
                    if name not in BUILDER:
                        raise unknown_key(name, f"{source}: solver.{name}")
                    solver[name] = value
                else:
                    solver[f"{key}.{name}"] = value
        try:
            return cls(groups=data.get("groups", "table2"),
                       n=data.get("n", PARTICLES_PER_GROUP), solver=solver,
                       tolerance=data.get("tolerance", 0.05),
                       reading=data.get("reading", shapes.ROUGHNESS_READING),
                       design=data.get("design", DESIGN))
        except ValueError as error:
            raise fdem.InvalidInputError(f"{source}: {error}") from None

    def settings(self) -> list[dict]:
        """The solver settings of the grid, in order: the product of the keys' values."""
        keys = [key for key, _ in self.solver]
        return [expanded(dict(zip(keys, values, strict=True)))
                for values in itertools.product(*(values for _, values in self.solver))]

    @property
    def n_cases(self) -> int:
        return len(self.groups) * len(self.settings()) * self.n

    def cases(self) -> Iterator[Case]:
        """Every case: per group, per setting, per particle."""
        settings = self.settings()
        setting_width = len(str(len(settings) - 1))
        particle_width = max(3, len(str(self.n - 1)))
        for group in self.groups:
            for s, setting in enumerate(settings):
                for i in range(self.n):
                    yield Case(f"{group.name}/s{s:0{setting_width}d}/{i:0{particle_width}d}",
                               group, i, s, tuple(setting.items()))

    def validate(self) -> None:
        """Build the scene of every solver setting on a stand-in disc (ten mesh sizes
        across) and raise :class:`fdem.InvalidInputError` naming the setting for any value
        the real case would refuse. A time step the stand-in finds unstable is left to the
        real particle, whose limit differs."""
        for i, setting in enumerate(self.settings()):
            options = crush_settings(setting)  # what Case.options gives its cases
            h = options.get("mesh_size", SOLVER_DEFAULTS["mesh_size"])
            diameter = (10.0 * h if isinstance(h, numbers.Real) and math.isfinite(h)
                        and 0.0 < h < 1.0 else 1e-2)
            stand_in = shapes.disc(diameter, 64)
            try:
                if isinstance(h, numbers.Real) and h > 0.0 and fdem.mesh.expected_elements(
                        shapes.DEFAULT_AREA, h) > fdem.mesh.MAX_ELEMENTS:
                    # the stand-in is small: the particles' own size sets the count
                    raise fdem.InvalidInputError(
                        f"mesh_size {h:g} m would give the sweep's particles more than "
                        f"{fdem.mesh.MAX_ELEMENTS:,} triangles (fdem.mesh.MAX_ELEMENTS)")
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", UserWarning)  # the stand-in's size
                    # the stable step is computed (and a given dt checked) on first access
                    _ = fdem.compression_scene(stand_in, **options).time_step
            except fdem.UnstableTimeStepError:
                continue
            except (fdem.FdemError, ValueError, TypeError) as error:
                raise fdem.InvalidInputError(
                    f"solver setting {i} ({setting or 'the defaults'}): {error}") from None

    def describe(self) -> dict:
        """JSON-ready description (``sweep.json``): groups with seeds, n, solver grid."""
        return {
            "format": FORMAT, "version": VERSION, "n": self.n, "tolerance": self.tolerance,
            # only where they are not the default: a default sweep's description is
            # unchanged (its results table is not: the rg_reading and design columns are new)
            **({} if self.reading == shapes.ROUGHNESS_READING else {"reading": self.reading}),
            **({} if self.design == DESIGN else {"design": self.design}),
            "groups": [{k: v for k, v in dataclasses.asdict(g).items() if k != "design"}
                       for g in self.groups],
            "solver": {key: list(values) for key, values in self.solver},
        }


def _read_toml(path: Path) -> dict:
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        try:
            import tomli as tomllib
        except ModuleNotFoundError:
            raise ImportError("reading a sweep file on Python 3.10 needs tomli "
                              "(pip install tomli); Python 3.11 reads it with tomllib") from None
    try:
        with open(path, "rb") as handle:
            return tomllib.load(handle)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError, OSError) as error:
        raise fdem.InvalidInputError(f"{path} is not valid TOML: {error}") from None


def load_sweep(path) -> Sweep:
    """Read a sweep file (TOML, see the module docstring).

    Raises :class:`fdem.InvalidInputError` naming the key that is wrong and what is
    allowed, or that the file does not exist or is not TOML.
    """
    path = Path(path)
    if not path.is_file():
        raise fdem.InvalidInputError(f"{path} does not exist: expected a sweep file (.toml)")
    return Sweep.from_mapping(_read_toml(path), source=str(path))


def table2_sweep(n: int = PARTICLES_PER_GROUP, mesh_size: float = 1e-3,
                 tolerance: float = 0.05, design: str = DESIGN,
                 reading: str = shapes.ROUGHNESS_READING) -> Sweep:
    """Table 2 of seed 003: the nine groups of ``design`` under the roughness
    ``reading``, ``fdem.SANDSTONE``, the package's defaults otherwise
    (:data:`fdem.DEFAULTS`: platen friction 0.5).

    The same sweep as ``studies/sweeps/table2.toml`` at the defaults.
    """
    return Sweep(groups="table2", n=n, tolerance=tolerance, design=design, reading=reading,
                 solver={"material": "SANDSTONE", "mesh_size": mesh_size})


def _where(key: str) -> str:
    """Where a key sits in a sweep file: ``solver.mesh_size``, ``platens.friction``."""
    return key if "." in key else f"solver.{key}"



