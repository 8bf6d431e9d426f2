"""The items a scene is composed of: each validates, describes and reads itself.

A :class:`~fdem.scene.Scene` is the particle (its mesh, the rock's solid and cohesive
law, an optional elastic zone) and one of each item: :class:`Platens`, :class:`Loading`,
:class:`FragmentContact`, :class:`Damping`, :class:`Numerics`, :class:`Recording` and
:class:`Stop`. An option lives in its item, and only there: its default, its check, its
kind of value (the field's ``kinds`` metadata, which the sweep file's schema reads) and its
documentation. :meth:`Item.describe` gives the JSON of an item (result files, sweep
tables) and :meth:`Item.from_description` reads it back.

Examples
--------
>>> import fdem
>>> fdem.Platens(friction=0.2).describe()["friction"]
0.2
>>> fdem.Platens.from_description({"friction": 0.2}) == fdem.Platens(friction=0.2)
True
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from types import MappingProxyType
from typing import ClassVar

import numpy as np

from ..errors import InvalidInputError
from ..loading import AdaptiveLoading
from .base import Item, _choice, _finite, _flag, _number, option

__all__ = ["BEFORE_OPTIONS", "DEFAULTS", "ITEMS", "RENAMED", "RENAMED_KEYWORDS", "Damping",
           "FragmentContact", "Item", "Loading", "Numerics", "Platens", "Recording", "Stop",
           "renamed_hint", "renamed_keyword"]

#: Optional outputs a scene may ask for: the final positions and velocities, and snapshots
#: of the state every ``snapshot_strain`` of platen strain (for ParaView and figures).
OUTPUTS = frozenset({"final_state", "snapshots"})
#: Default factors of the fragment-contact penalty and of its corner term
#: (:class:`FragmentContact`): the cheapest pair that held every pilot run's deepest
#: overlap below 5 % of h (``docs/validation/stability/crushing``).
FACE_FACTOR = 2.0
CORNER_FACTOR = 2.0
#: Default width of the flat platens, in widths of the particle (:attr:`Platens.width`).
PLATEN_WIDTH = 2.0
#: Most history samples a run may keep (each sample holds some 30 numbers).
MAX_HISTORY_POINTS = 1_000_000
#: Fraction of critical damping above which a scene warns: over-critical damping turns
#: the test into a viscous one.
DAMPING_WARNING = 1.0
#: Default top platen speed (m/s): ``docs/validation/accuracy/defaults/defaults.md``
#: (``python -m studies defaults``) compares it with converged slower references.
PLATEN_SPEED = 0.03
#: Default Coulomb friction of the platens: between frictionless platens irregular
#: particles tip over, the force peaking and falling without a crack
#: (``docs/validation/accuracy/defaults/defaults.md``).
PLATEN_FRICTION = 0.5
#: Default fraction of critical damping, the setting of the accuracy study's references.
DAMPING = 0.1
#: Default fraction of the stable time step.
SAFETY = 0.8


@dataclass(frozen=True)
class Stop(Item):
    """When a run ends: the first of the given limits that is reached.

    Parameters
    ----------
    displacement : float, optional
        Platen displacement (decrease of the platen gap), m.
    strain : float, optional
        Platen displacement over the initial particle height.
    first_failure : bool
        End after the step in which the first cohesive element fails.
    max_steps : int, optional
        Time steps.
    post_peak : float, optional
        End once the (smoothed) mean platen force has fallen to this fraction of the first
        major peak after it (:func:`fdem.post.measures.first_major_peak`); below 0.8, since the
        peak itself is marked by a 20 % drop.
    """

    key: ClassVar[str] = "stop"
    displacement: float | None = option(None, "float", "None")
    strain: float | None = option(None, "float", "None")
    first_failure: bool = option(False, "bool")
    max_steps: int | None = option(None, "int", "None")
    post_peak: float | None = option(None, "float", "None")

    def __post_init__(self) -> None:
        if self.displacement is None and self.strain is None and self.max_steps is None:
            raise InvalidInputError(
                "Stop needs a displacement, a strain or max_steps so that a run always ends")
        if self.displacement is not None:
            _finite("Stop.displacement", self.displacement, positive=True)
        if self.strain is not None:
            strain = _finite("Stop.strain", self.strain, positive=True)
            if strain >= 1:
                raise InvalidInputError(f"Stop.strain must be below 1, got {strain}")
        if self.post_peak is not None:
            fraction = _finite("Stop.post_peak", self.post_peak, positive=True)
            if fraction >= 0.8:
                raise InvalidInputError(
                    f"Stop.post_peak must lie in (0, 0.8) (the peak is marked by a 20 % drop), "
                    f"got {fraction}")
        if self.max_steps is not None and (int(self.max_steps) != self.max_steps
                                           or self.max_steps < 1):
            raise InvalidInputError(f"Stop.max_steps must be a positive integer, got "
                                    f"{self.max_steps!r}")

    def displacement_limit(self, height: float) -> float:
        limits = [d for d in (self.displacement,
                              None if self.strain is None else self.strain * height)
                  if d is not None]
        return min(limits) if limits else math.inf


@dataclass(frozen=True)
class Platens(Item):
    """The two rigid platens and their contact with the particle.

    Parameters
    ----------
    kind : "flat" or "jaws"
        Flat rigid platens (seed 003), or curved rigid jaws of radius 1.5 times the
        particle's half-height (the disc radius for a disc: the ISRM Brazilian test) centred
        on its area centroid's x. Both touch the particle at the start (zero gap); the
        bottom one is fixed.
    stiffness : float, optional
        Normal (and, with friction, tangential) contact stiffness per unit length, Pa/m.
        None: :func:`~fdem.compression_scene` sets ``E / ((1 - nu^2) h)``, which keeps the
        penetration below about 1 % of h at the contact stresses of crushing.
    friction : float
        Coulomb coefficient between particle and platens (a tangential spring per contact
        node, :mod:`fdem.kernels.platen`); its dissipation is the history's ``friction``.
    width : float, optional
        Width (m) of flat platens, centred on the particle's area centroid (``inf``:
        endless). A node beyond their edges touches neither, and a fragment wholly beyond
        them and clear of the others has left the test (it is ejected, :mod:`fdem.solver`).
        None: :data:`PLATEN_WIDTH` times the particle's width.
    tangential_factor : float
        Stiffness of that tangential (stick) spring over the normal one, ``kt = factor
        kp``: the elastic slip before Coulomb sliding is ``mu f_n / (kt w)``. 1 (the
        default) gives the tangential spring the normal stiffness.
    """

    key: ClassVar[str] = "platens"
    kind: str = option("flat", "str")
    stiffness: float | None = option(None, "float", "None")
    friction: float = option(PLATEN_FRICTION, "float")
    width: float | None = option(None, "float", "None")
    tangential_factor: float = option(1.0, "float")

    def __post_init__(self) -> None:
        _choice("Platens.kind", self.kind, ("flat", "jaws"))
        if self.stiffness is not None:
            self._set("stiffness", _finite("Platens.stiffness", self.stiffness, positive=True))
        self._set("friction", _finite("Platens.friction", self.friction, nonnegative=True))
        if self.width is not None:
            width = _number("Platens.width", self.width)
            if not width > 0:
                raise InvalidInputError(f"Platens.width must be a positive width in m (inf "
                                        f"for endless platens), got {self.width!r}")
            self._set("width", width)
        self._set("tangential_factor", _finite("Platens.tangential_factor",
                                               self.tangential_factor, positive=True))

    def time_step_rows(self, n_nodes: int, nodes: np.ndarray,
                       weights: np.ndarray) -> np.ndarray:
        """(n, 2) platen-contact row sums of ``nodes`` with tributary lengths ``weights``
        (:mod:`fdem.timestep`): the penalty ``kp w`` on y and, with friction, the
        tangential spring ``kt w`` on x."""
        rows = np.zeros((n_nodes, 2))
        np.add.at(rows[:, 1], nodes, self.stiffness * weights)
        if self.friction > 0:
            np.add.at(rows[:, 0], nodes, self.tangential_stiffness * weights)
        return rows

    @property
    def tangential_stiffness(self) -> float:
        """``kt = tangential_factor kp`` (Pa/m) of the stick spring."""
        return self.tangential_factor * self.stiffness


@dataclass(frozen=True)
class Loading(Item):
    """How the top platen moves.

    Parameters
    ----------
    speed : float
        Speed of the top platen (m/s): throughout, or with ``adaptive`` from near the
        onset of damage through the first major peak.
    adaptive : AdaptiveLoading, optional
        Adaptive platen speed (:mod:`fdem.loading`): fast on the elastic approach,
        ``speed`` through the first major peak, ``post_peak`` after it. None: constant.
    initial_velocity : "affine" or "rest"
        "affine" starts the particle in the platens' affine velocity field
        ``v = (0, -speed (y - y_b) / H)``, so the platen's motion sends no impact wave
        (of stress ``rho c_p speed``) into it; "rest" starts it at rest (a velocity step at
        the top: the wave-speed verification). Adaptive loading needs "affine".
    """

    key: ClassVar[str] = "loading"
    speed: float = option(PLATEN_SPEED, "float")
    adaptive: AdaptiveLoading | None = option(None, "AdaptiveLoading", "None")
    initial_velocity: str = option("affine", "str")

    def __post_init__(self) -> None:
        self._set("speed", _finite("Loading.speed", self.speed, positive=True))
        if self.adaptive is not None and not isinstance(self.adaptive, AdaptiveLoading):
            raise InvalidInputError(f"Loading.adaptive must be None (constant platen speed) "
                                    f"or an fdem.AdaptiveLoading, got {self.adaptive!r}")
        _choice("Loading.initial_velocity", self.initial_velocity, ("affine", "rest"))
        if self.adaptive is not None and self.initial_velocity != "affine":
            raise InvalidInputError("adaptive loading starts from the affine velocity field: "
                                    "use Loading.initial_velocity='affine' with it")

    @property
    def start_speed(self) -> float:
        """Platen speed of the first step."""
        return self.speed if self.adaptive is None else self.adaptive.fast


@dataclass(frozen=True)
class FragmentContact(Item):
    """Contact between fragments, once a face is free.

    The triangles that own a free face (the boundary and the faces of failed cohesive
    elements) touch each other and the triangles near them through Munjiza's potential with
    exact forces, handed over smoothly from a failed pair's compression penalty
    (:mod:`fdem.kernels.fragment_contact`); ignored without cohesive elements.

    Parameters
    ----------
    on : bool
        Whether fragments touch each other at all.
    friction : float
        Coulomb coefficient between fragments: on the closed faces of failed cohesive
        elements (:mod:`fdem.kernels.cohesive`) and between contact pairs; its
        dissipation is the history's ``fragment_friction``. 0 (seed 003): frictionless.
    face_factor : float
        Factor ``f`` of the penalty ``k_t = f kn hbar_t / 2`` of a triangle
        (:attr:`Scene.fragment_contact_stiffness`); 1 makes a straight face meet the
        cohesive ``kn``.
    corner_factor : float
        Factor ``gamma`` of the corner term ``k_v = gamma k_t``: each node inside a contact
        target stores ``k_v d^2 / 2``, ``d`` its depth, so that a corner pressed into a face
        meets a force that grows with its depth. 0 leaves it out.
    edge_window : (float, float)
        Separations ``(s0, s1)``, in mean edge lengths, of a shared corner's two copies
        over which contact between two triangles that share an edge fades in and the
        compression penalty of the failed pair between them fades out
        (:attr:`Scene.handover`).
    corner_window : (float, float)
        The same for two triangles that share one corner only (no failed pair between
        them). It only has to open above the elastic separation of the copies under
        compression, ``sigma / kn``, and is widened where the cohesive penalty is soft
        (:attr:`Scene.handover`).

    The defaults and every candidate measured: ``docs/validation/stability/crushing``.
    """

    key: ClassVar[str] = "contact"
    on: bool = option(True, "bool")
    friction: float = option(0.0, "float")
    face_factor: float = option(FACE_FACTOR, "float")
    corner_factor: float = option(CORNER_FACTOR, "float")
    edge_window: tuple[float, float] = option((0.2, 0.5), "pair")
    corner_window: tuple[float, float] = option((0.02, 0.1), "pair")

    def __post_init__(self) -> None:
        self._set("on", _flag("FragmentContact.on", self.on))
        self._set("friction", _finite("FragmentContact.friction", self.friction,
                                      nonnegative=True))
        self._set("face_factor", _finite("FragmentContact.face_factor", self.face_factor,
                                         positive=True))
        self._set("corner_factor", _finite("FragmentContact.corner_factor",
                                           self.corner_factor, nonnegative=True))
        for name in ("edge_window", "corner_window"):
            window = getattr(self, name)
            try:
                window = tuple(float(w) for w in window)
            except (TypeError, ValueError):
                window = ()
            if len(window) != 2 or not all(map(math.isfinite, window)) or not (
                    0 < window[0] < window[1]):
                raise InvalidInputError(f"FragmentContact.{name} must be two separations "
                                        f"0 < s0 < s1 (in mean edge lengths), got "
                                        f"{getattr(self, name)!r}")
            self._set(name, window)

    def face_stiffness(self, kn: float, edge_heights: np.ndarray) -> np.ndarray:
        """``k_t = f kn hbar_t / 2`` per triangle (Pa), ``hbar_t`` the mean of the
        reference distances ``edge_heights`` (m, 3) from its edges to its centroid: with
        ``f = 1`` a straight face pressed into equilateral triangles meets the normal
        penalty ``kn`` of the cohesive elements (``docs/theory.md``, *Fragment contact*)."""
        return self.face_factor * 0.5 * kn * edge_heights.mean(axis=1)

    def time_step_rows(self, n_nodes: int, triangles: np.ndarray, edge_lengths: np.ndarray,
                       face_penalty: np.ndarray, corner_stiffness: np.ndarray) -> np.ndarray:
        """(n, 2) row sums of the stiffness of fragment contact (:mod:`fdem.timestep`).

        A face of length ``L`` pressed into a triangle of penalty ``p = k_t / h``
        (``face_penalty``, per triangle) gives its node the row sum ``p L (1/3 + 1/6 +
        1/2)`` (its own block, the other face node, the target's nodes), times at most
        ``(1 + sqrt 2) / 2`` for one Cartesian row of a slanted face. Each node may press
        both its edges into any triangle (the largest ``p``) and carry the reaction of
        faces pressed into its own triangle (its ``p``).

        The corner term ``k_v d^2 / 2`` (``corner_stiffness`` ``k_v`` per triangle) has the
        Hessian ``k_v (G G^T + d dG/dx)`` with ``G = dd/dx`` over the corner and the
        target's nodes. Near one edge ``G ~ n (1, -(1 - s), -s)`` and a row sums to
        ``k_v |n_x| (|n_x| + |n_y|) 2 <= (1 + sqrt 2) k_v``; the curvature of the harmonic
        depth adds a part that is negative where the depths to two edges are alike, and
        the finite-difference Hessian's rows stay within ``(1 + sqrt 2) k_v`` wherever the
        corner is (``tests/test_fragment_contact.py``). A node may sit in any triangle
        (the largest ``k_v``) and carry the reaction of one node inside its own (its
        ``k_v``)."""
        # node c of a triangle touches edges c (c -> c+1) and c-1
        tributary = edge_lengths + np.roll(edge_lengths, 1, axis=1)
        per_node = 0.5 * (1.0 + math.sqrt(2.0)) * (face_penalty.max()
                                                   + face_penalty[:, None]) * tributary
        per_node += (1.0 + math.sqrt(2.0)) * (corner_stiffness.max()
                                              + corner_stiffness[:, None])
        rows = np.zeros((n_nodes, 2))
        np.add.at(rows, triangles, np.repeat(per_node[:, :, None], 2, axis=2))
        return rows


@dataclass(frozen=True)
class Damping(Item):
    """Mass-proportional damping of the particle's vibration.

    Parameters
    ----------
    ratio : float
        Fraction of critical damping of the first compressional mode between the platens,
        ``omega_1 = pi c_p / H``, applied as ``alpha = 2 ratio omega_1`` on the velocity
        relative to ``reference``; a warning above :data:`DAMPING_WARNING`.
    reference : "mean" or "affine"
        "mean": each node's running mean velocity over the fundamental period ``2 H / c_p``,
        which the quasi-static motion follows, so only vibration is damped. "affine": the
        platens' affine velocity field, which carries a steady load where the particle does
        not deform affinely (a disc loaded at two points).
    """

    key: ClassVar[str] = "damping"
    ratio: float = option(DAMPING, "float")
    reference: str = option("mean", "str")

    def __post_init__(self) -> None:
        self._set("ratio", _finite("Damping.ratio", self.ratio, nonnegative=True))
        if self.ratio > DAMPING_WARNING:
            warnings.warn(
                f"Damping.ratio {self.ratio:g} is above {DAMPING_WARNING:g} of critical "
                "(fdem.scene.DAMPING_WARNING): the platen force then carries the damping "
                f"force and the peak is not the particle's quasi-static strength (the "
                f"default is {DAMPING:g})", UserWarning, stacklevel=4)
        _choice("Damping.reference", self.reference, ("mean", "affine"))


@dataclass(frozen=True)
class Numerics(Item):
    """The time step and the energy guard.

    Parameters
    ----------
    safety : float
        Time step over the stable limit, in (0, 1]. A stiff platen may cut the step
        further, to resolve its springs (:mod:`fdem.timestep`).
    dt : float, optional
        A user time step; refused above the stable limit unless ``force_dt``.
    force_dt : bool
        Run with ``dt`` even above the stable limit (the energy guard stops it).
    energy_tolerance : float
        Relative energy balance error that stops a run with :class:`fdem.InstabilityError`.
    """

    key: ClassVar[str] = "numerics"
    safety: float = option(SAFETY, "float")
    dt: float | None = option(None, "float", "None")
    force_dt: bool = option(False, "bool")
    energy_tolerance: float = option(0.05, "float")

    def __post_init__(self) -> None:
        safety = _finite("Numerics.safety", self.safety, positive=True)
        if safety > 1:
            raise InvalidInputError(f"Numerics.safety must lie in (0, 1], got {safety}")
        self._set("safety", safety)
        if self.dt is not None:
            self._set("dt", _finite("Numerics.dt", self.dt, positive=True))
        self._set("force_dt", _flag("Numerics.force_dt", self.force_dt))
        self._set("energy_tolerance", _finite("Numerics.energy_tolerance",
                                              self.energy_tolerance, positive=True))


@dataclass(frozen=True)
class Recording(Item):
    """What a run keeps.

    Parameters
    ----------
    history_points : int
        About how many history samples a run records up to its displacement limit
        (chunks of steps between them) ...
    history_strain : float
        ... and at least one sample per this platen strain, so that a peak far below the
        limit is resolved.
    snapshot_strain : float
        Platen strain between snapshots (``outputs=("snapshots",)``); one is also taken at
        the start and at the end.
    outputs : tuple of str
        Optional outputs, from :data:`OUTPUTS`.
    """

    key: ClassVar[str] = "recording"
    history_points: int = option(1000, "int")
    history_strain: float = option(1e-5, "float")
    snapshot_strain: float = option(2e-4, "float")
    outputs: tuple[str, ...] = option((), "list[str]")

    def __post_init__(self) -> None:
        if (isinstance(self.history_points, bool)
                or not isinstance(self.history_points, int | np.integer)
                or not 2 <= self.history_points <= MAX_HISTORY_POINTS):
            raise InvalidInputError(f"Recording.history_points must be an integer from 2 to "
                                    f"{MAX_HISTORY_POINTS:,}, got {self.history_points!r}")
        self._set("history_points", int(self.history_points))
        self._set("history_strain", _finite("Recording.history_strain", self.history_strain,
                                            positive=True))
        self._set("snapshot_strain", _finite("Recording.snapshot_strain",
                                             self.snapshot_strain, positive=True))
        if isinstance(self.outputs, str):
            raise InvalidInputError(f"Recording.outputs must be a tuple of names from "
                                    f"{sorted(OUTPUTS)}, got the string {self.outputs!r}")
        outputs = tuple(self.outputs)
        unknown = set(outputs) - OUTPUTS
        if unknown:
            raise InvalidInputError(
                f"unknown outputs {sorted(unknown)}; allowed: {sorted(OUTPUTS)}")
        self._set("outputs", outputs)


#: The items of a scene, in the order of its description.
ITEMS: tuple[type[Item], ...] = (Platens, Loading, FragmentContact, Damping, Numerics,
                                 Recording, Stop)

#: Default stop: the force has fallen to half the first major peak, or 5 % platen strain.
DEFAULT_STOP = Stop(strain=0.05, post_peak=0.5)

#: The flat option names of format 2 result files and of sweep files and tables before
#: the items -> (item key, field).
RENAMED = MappingProxyType({
    "platens": ("platens", "kind"), "platen_penalty": ("platens", "stiffness"),
    "friction": ("platens", "friction"), "platen_width": ("platens", "width"),
    "platen_speed": ("loading", "speed"), "loading": ("loading", "adaptive"),
    "initial_velocity": ("loading", "initial_velocity"),
    "fragment_contact": ("contact", "on"), "fragment_friction": ("contact", "friction"),
    "fragment_penalty": ("contact", "face_factor"),
    "corner_penalty": ("contact", "corner_factor"),
    "handover_window": ("contact", "edge_window"),
    "corner_window": ("contact", "corner_window"),
    "damping": ("damping", "ratio"), "damping_reference": ("damping", "reference"),
    "safety": ("numerics", "safety"), "dt": ("numerics", "dt"),
    "force_dt": ("numerics", "force_dt"),
    "energy_tolerance": ("numerics", "energy_tolerance"),
    "history_points": ("recording", "history_points"),
    "history_strain": ("recording", "history_strain"),
    "snapshot_strain": ("recording", "snapshot_strain"),
    "outputs": ("recording", "outputs"),
})


#: What a run written before an option existed ran with, by the option's flat name: the
#: reader of a format 2 result file and of a sweep table before the items fill a missing
#: option with it. ``corner_window`` had no value of its own before it existed: the
#: edge window, ``handover_window``, was the window of both (the readers take that run's).
BEFORE_OPTIONS = MappingProxyType({
    "platen_width": math.inf,  # finite platens came later
    "fragment_penalty": 1.0, "corner_penalty": 0.0,  # before the factors and the corner term
    "fragment_friction": 0.0, "handover_window": (0.2, 0.5),
})

#: Keywords of :func:`compression_scene` renamed -> (the keyword now, what an old value
#: reads as now, what the keyword takes): the builder, result and sweep-table readers and
#: the refusals of an old name all read it here.
RENAMED_KEYWORDS = MappingProxyType({
    "cohesive_penalty": ("cohesive_factor", MappingProxyType({"table": None}),
                         "a factor alpha of kn = alpha E / h, or left out for the "
                         "material's kn (what 'table' was)"),
})


def renamed_keyword(name: str, value):
    """The keyword now and the value now of an old keyword ``name`` given ``value``
    (:data:`RENAMED_KEYWORDS`)."""
    keyword, values, _ = RENAMED_KEYWORDS[name]
    return keyword, values[value] if isinstance(value, str) and value in values else value


def renamed_hint(name: str) -> str:
    """`` (now <item>.<field>)`` for a flat option name of :data:`RENAMED`, `` (now
    <keyword>: ...)`` for a keyword of :data:`RENAMED_KEYWORDS`, else ``""``."""
    if name in RENAMED_KEYWORDS:
        keyword, _, takes = RENAMED_KEYWORDS[name]
        return f" (it is now {keyword}: {takes})"
    if name not in RENAMED:
        return ""
    key, field_name = RENAMED[name]
    item = next(item for item in ITEMS if item.key == key)
    return f" (it is now {key}=fdem.{item.__name__}({field_name}=...))"


#: Mesh size (m) a contour is meshed at when none is given: 1 mm, the size of seed 003.
MESH_SIZE = 1e-3

#: The defaults of a crushing test that the studies and the command line quote, by
#: ``<item>.<field>``, read from the items (each declares its own).
DEFAULTS = MappingProxyType({
    "mesh_size": MESH_SIZE,
    "loading.speed": Loading().speed,
    "platens.friction": Platens().friction,
    "damping.ratio": Damping().ratio,
    "numerics.safety": Numerics().safety,
    "contact.face_factor": FragmentContact().face_factor,
    "contact.corner_factor": FragmentContact().corner_factor,
    "stop": DEFAULT_STOP,
})
