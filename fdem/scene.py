"""A crushing test as a frozen description: particle mesh, materials, platens, loading, stop.

Examples
--------
>>> import numpy as np
>>> import fdem
>>> theta = np.linspace(0.0, 2.0 * np.pi, 400, endpoint=False)
>>> disc = 1e-3 * np.column_stack([np.cos(theta), np.sin(theta)])
>>> scene = fdem.compression_scene(disc, mesh_size=5e-4, stop=fdem.Stop(strain=1e-3))
>>> scene.time_step.limiting in ("solid", "cohesive", "contact")
True
"""

from __future__ import annotations

import math
import warnings
from dataclasses import asdict, dataclass, field
from functools import cached_property
from types import MappingProxyType

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from .cohesive import CohesiveMesh, insert_cohesive
from .errors import InvalidInputError, UnstableTimeStepError
from .kernels.triangle import corner_major, reference_gradients
from .linear import lumped_masses, stiffness_ratio
from .loading import AdaptiveLoading
from .materials import SANDSTONE, CohesiveLaw, Elastic, Rock
from .mesh import TriMesh, mesh_contour
from .timestep import TimeStep, stable_time_step

__all__ = ["OUTPUTS", "Scene", "Stop", "compression_scene"]

#: Optional outputs a scene may ask for: the final positions and velocities, and snapshots
#: of the state every ``snapshot_strain`` of platen strain (for ParaView and figures).
OUTPUTS = frozenset({"final_state", "snapshots"})


def _number(name: str, value) -> float:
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


@dataclass(frozen=True)
class Stop:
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
        major peak after it (:func:`fdem.measures.first_major_peak`); below 0.8, since the
        peak itself is marked by a 20 % drop.
    """

    displacement: float | None = None
    strain: float | None = None
    first_failure: bool = False
    max_steps: int | None = None
    post_peak: float | None = None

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


#: Default factor on the fragment-contact penalty (:attr:`Scene.fragment_penalty`) and of
#: the corner term (:attr:`Scene.corner_penalty`): chosen over the crushing-phase pilot
#: (``docs/stability/crushing``), the cheapest pair that held every pilot run's deepest
#: overlap below 5 % of h.
FRAGMENT_PENALTY = 2.0
CORNER_PENALTY = 2.0
#: Default width of the flat platens, in widths of the particle (:attr:`Scene.platen_width`).
PLATEN_WIDTH = 2.0

#: Mesh size (m) a contour is meshed at when none is given: 1 mm, the size of seed 003.
MESH_SIZE = 1e-3

#: Range of a given ``mesh_size`` relative to a pre-built mesh's own size (the size it was
#: meshed at, else its median edge): inside it the given size is kept (the perturbed-mesh
#: studies give the size they meshed at), outside it the size does not describe the mesh
#: and is refused.
MESH_SIZE_RANGE = (0.7, 1.4)

#: Most history samples a run may keep (each sample holds some 30 numbers).
MAX_HISTORY_POINTS = 1_000_000
#: Fraction of critical damping above which a scene warns: over-critical damping turns
#: the test into a viscous one.
DAMPING_WARNING = 1.0
#: Default stop: the force has fallen to half the first major peak, or 5 % platen strain.
DEFAULT_STOP = Stop(strain=0.05, post_peak=0.5)
#: Default top platen speed (m/s). At the other defaults its first major peak lies within
#: 2 % of a converged slower reference on the disc and two Table 2 particles, but not on
#: the angular Rd=0.5 particle, whose peak keeps falling down to 0.0003 m/s (7 % below
#: the default's): ``docs/accuracy/defaults/defaults.md`` (``python -m studies defaults``),
#: with the spread over perturbed meshes.
PLATEN_SPEED = 0.03
#: Default Coulomb friction of the platens: between frictionless platens irregular
#: particles tip over, the force peaking and falling without a crack; the friction
#: question of ``docs/accuracy/defaults/defaults.md`` chooses it.
PLATEN_FRICTION = 0.5
#: Default fraction of critical damping (:attr:`Scene.damping`), the setting of the
#: accuracy study's references.
DAMPING = 0.1
#: Default fraction of the stable time step (:attr:`Scene.safety`).
SAFETY = 0.8

#: The defaults of a crushing test, declared once: :class:`Scene`,
#: :func:`compression_scene`, :func:`fdem.crush`, the command line and the studies read
#: them from here (a study that sets another value says why).
DEFAULTS = MappingProxyType({
    "mesh_size": MESH_SIZE,
    "platen_speed": PLATEN_SPEED,
    "friction": PLATEN_FRICTION,
    "damping": DAMPING,
    "safety": SAFETY,
    "fragment_penalty": FRAGMENT_PENALTY,
    "corner_penalty": CORNER_PENALTY,
    "stop": DEFAULT_STOP,
})
#: Compression, in units of ``tn0``, under which the copies of a corner may part
#: elastically (by ``sigma / kn``, ``CORNER_COMPRESSION delta_n0``) before the corner window
#: opens: the window starts at twice that at least (:attr:`Scene.handover`).
CORNER_COMPRESSION = 15.0


@dataclass(frozen=True, eq=False)
class Scene:
    """A particle between two rigid platens: everything a run needs, nothing more.

    Parameters
    ----------
    mesh : CohesiveMesh or TriMesh
        The particle; a :class:`TriMesh` is an intact body without cohesive elements.
    solid : Elastic
    law : CohesiveLaw or None
        Required when ``mesh`` has cohesive elements.
    platen_speed : float
        Speed of the top platen (m/s); the bottom one is fixed. Both touch the particle at
        the start (zero gap): the bottom platen at its lowest point, the top at its highest.
    initial_velocity : "affine" or "rest"
        "affine" starts the particle in the platens' affine velocity field
        ``v = (0, -speed (y - y_b) / H)``, so the platen's motion sends no impact wave
        (of stress ``rho c_p speed``, 0.7 MPa at 0.1 m/s in sandstone) into it; "rest"
        starts it at rest (a velocity step at the top: the wave-speed verification).
    damping : float
        Fraction of critical damping of the first compressional mode between the platens,
        ``omega_1 = pi c_p / H``, applied as mass-proportional damping
        ``alpha = 2 damping omega_1`` on the velocity relative to a reference. Default
        :data:`DAMPING` (0.1).
    damping_reference : "affine" or "mean"
        "affine": the platens' affine velocity field. It carries a steady load where the
        particle does not deform affinely (a disc loaded at two points: about 3 % of the
        force at 10 % of the first-damage load, damping 0.2, 0.1 m/s). "mean": each node's
        running mean velocity over the fundamental period ``2 H / c_p``, which the
        quasi-static motion follows, so only vibration is damped.
    friction : float
        Coulomb coefficient between particle and platens (flat ones or jaws: a
        tangential spring per contact node, :mod:`fdem.kernels.platen`); its dissipation
        is the history's ``friction``. Default :data:`PLATEN_FRICTION` (0.5): between
        frictionless platens irregular particles tip over before they break, and the
        peak of a disc is decided by which face fails first
        (``docs/accuracy/defaults/defaults.md``).
    fragment_friction : float
        Coulomb coefficient between fragments: on the closed faces of failed cohesive
        elements (a tangential spring ``ks`` with Coulomb slip,
        :mod:`fdem.kernels.cohesive`) and between fragment-contact pairs (a tangential
        spring per pair and face, :mod:`fdem.kernels.fragment_contact`); its dissipation
        is the history's
        ``fragment_friction``. 0 (the default, as in seed 003): frictionless.
    platen_penalty : float
        Normal (and, with friction, tangential) contact stiffness per unit length, Pa/m.
    stop : Stop
    platens : "flat" or "jaws"
        Flat rigid platens (seed 003), or curved rigid jaws of radius 1.5 times the
        particle's half-height (the disc radius for a disc: the ISRM Brazilian test) centred
        on its area centroid's x.
    platen_width : float, optional
        Width (m) of the flat platens, centred on the particle's area centroid (``inf``:
        endless platens, as in files written before this option): a node beyond their
        edges touches neither, and a fragment wholly beyond them and clear of
        the others has left the test (it is ejected, :mod:`fdem.solver`). Default
        :data:`PLATEN_WIDTH` times the particle's width, so that a fragment pushed out
        sideways by up to half a width stays between them.
    safety : float
        Time step over the stable limit, in (0, 1] (default :data:`SAFETY`, 0.8). A stiff
        platen may cut the step further, to resolve its springs (:mod:`fdem.timestep`).
    dt : float, optional
        A user time step; refused above the stable limit unless ``force_dt``.
    energy_tolerance : float
        Relative energy balance error that stops a run with :class:`InstabilityError`.
    outputs : tuple of str
        Optional outputs, from :data:`OUTPUTS`.
    fixed : (n, 2) bool array, optional
        Degrees of freedom held at zero velocity (for verification scenes).
    history_points : int
        About how many history samples a run records up to its displacement limit (chunks
        of steps between them) ...
    history_strain : float
        ... and at least one sample per this platen strain (default 1e-5), so that a
        peak far below the limit is resolved.
    snapshot_strain : float
        Platen strain between snapshots (``outputs=("snapshots",)``), default 2e-4; one
        is also taken at the start and at the end.
    fragment_contact : bool
        Contact of the triangles that own a free face (the boundary and the faces of
        failed cohesive elements) with each other and with the triangles near them,
        active once a face is free: Munjiza's potential with
        exact forces, handed over smoothly from a failed pair's compression penalty
        (:mod:`fdem.kernels.fragment_contact`); ignored without cohesive elements.
    handover_window : (float, float)
        Separations ``(s0, s1)``, in mean edge lengths, of a shared corner's two copies
        over which contact between two triangles that share an edge fades in and the
        compression penalty of the failed pair between them fades out (default 0.2, 0.5;
        :attr:`handover`).
    corner_window : (float, float)
        The same for two triangles that share one corner only (no failed pair between
        them), default (0.02, 0.1). With no failed pair to hand over from, it only has to
        open above the elastic separation of the copies under compression, ``sigma / kn``
        (0.01 h at 100 MPa with Table 1's kn at 1 mm), and it closes early: the triangles
        around an opening corner overlap while their contact is only partly on. With the
        edge window (0.2, 0.5) for these pairs too (before this option) 41 of the 180
        Table 2 runs overlapped by more than 5 % of h, up to 11.4 %; with (0.02, 0.1) none
        does, up to 4.2 % (docs/measurements.md). Where ``c0`` times the mean edge length is below
        ``2 CORNER_COMPRESSION delta_n0`` (a penalty softer than Table 1's kn at 0.8 mm),
        both ends are widened in proportion to start there: with a soft kn, intact
        corner-sharing triangles part that far and overlap before any face is free
        (:attr:`handover`).
    fragment_penalty : float
        Factor ``f`` on the fragment-contact penalty, ``k_t = f kn hbar_t / 2``
        (:attr:`fragment_contact_stiffness`); 1 makes a straight face meet the cohesive
        ``kn``. Default :data:`FRAGMENT_PENALTY`. A corner pressed into a face meets less
        than a face, and the overlap falls about as ``f^-0.4``, while a fragment-limited
        step goes as ``f^-1/2``; the crack path between jaws after the peak changes with
        it (``docs/stability/crushing``).
    corner_penalty : float
        Factor ``gamma`` of the corner term, ``k_v = gamma k_t``
        (:attr:`fragment_vertex_stiffness`): each node inside a contact target stores
        ``k_v d^2 / 2``, ``d`` its depth, so that a corner pressed into a face meets a
        force that grows with its depth, not with the overlap's area
        (:mod:`fdem.kernels.fragment_contact`). Default :data:`CORNER_PENALTY`; 0 leaves
        it out. It also stiffens a straight face (about 2 times ``kn d`` with 2).
        Why the defaults are what they are, with every candidate measured:
        ``docs/stability/crushing``.
    elastic_zone : float
        Cohesive elements whose reference midpoint lies within this distance (m) of the
        particle's lowest or highest node (where the platens first touch) neither damage
        nor fail: the loading zones cannot crack. 0 (the default) leaves every element
        to the law. A diagnostic, not in seed 003: a Brazilian split is valid only when it
        starts at the centre, and under rigid jaws the seed 003 law, whose shear strength
        does not grow with compression, cracks the contact zone first (docs/measurements.md).
    loading : AdaptiveLoading, optional
        Adaptive platen speed (:mod:`fdem.loading`): fast on the elastic approach,
        ``platen_speed`` from near the onset of damage through the first major peak, fast
        again after it. None (the default) keeps ``platen_speed`` throughout.
    """

    mesh: CohesiveMesh | TriMesh
    solid: Elastic
    law: CohesiveLaw | None
    platen_speed: float
    platen_penalty: float
    stop: Stop = DEFAULT_STOP
    damping: float = DAMPING
    friction: float = PLATEN_FRICTION
    fragment_friction: float = 0.0
    safety: float = SAFETY
    dt: float | None = None
    force_dt: bool = False
    energy_tolerance: float = 0.05
    outputs: tuple[str, ...] = ()
    fixed: np.ndarray | None = None
    history_points: int = 1000
    history_strain: float = 1e-5
    snapshot_strain: float = 2e-4
    platens: str = "flat"
    platen_width: float | None = None
    initial_velocity: str = "affine"
    damping_reference: str = "mean"
    fragment_contact: bool = True
    handover_window: tuple[float, float] = (0.2, 0.5)
    corner_window: tuple[float, float] = (0.02, 0.1)
    fragment_penalty: float = FRAGMENT_PENALTY
    corner_penalty: float = CORNER_PENALTY
    elastic_zone: float = 0.0
    loading: AdaptiveLoading | None = None
    info: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.mesh, CohesiveMesh | TriMesh):
            raise InvalidInputError(
                f"mesh must be a CohesiveMesh or TriMesh, got {type(self.mesh)}")
        if not isinstance(self.solid, Elastic):
            raise InvalidInputError(f"solid must be an fdem.Elastic, got {type(self.solid)}")
        if self.n_cohesive and not isinstance(self.law, CohesiveLaw):
            raise InvalidInputError("a mesh with cohesive elements needs a CohesiveLaw")
        set_ = object.__setattr__
        set_(self, "platen_speed", _finite("platen_speed", self.platen_speed, positive=True))
        set_(self, "platen_penalty", _finite("platen_penalty", self.platen_penalty, positive=True))
        set_(self, "damping", _finite("damping", self.damping, nonnegative=True))
        if self.damping > DAMPING_WARNING:
            warnings.warn(
                f"damping {self.damping:g} is above {DAMPING_WARNING:g} of critical "
                "(fdem.scene.DAMPING_WARNING): the platen force then carries the damping "
                "force and the peak is not the particle's quasi-static strength (the "
                "default is 0.1)", UserWarning, stacklevel=3)
        set_(self, "friction", _finite("friction", self.friction, nonnegative=True))
        set_(self, "fragment_friction",
             _finite("fragment_friction", self.fragment_friction, nonnegative=True))
        safety = _finite("safety", self.safety, positive=True)
        if safety > 1:
            raise InvalidInputError(f"safety must lie in (0, 1], got {safety}")
        set_(self, "safety", safety)
        if self.dt is not None:
            set_(self, "dt", _finite("dt", self.dt, positive=True))
        set_(self, "energy_tolerance",
             _finite("energy_tolerance", self.energy_tolerance, positive=True))
        if not isinstance(self.stop, Stop):
            raise InvalidInputError(f"stop must be an fdem.Stop, got {self.stop!r}")
        outputs = tuple(self.outputs)
        unknown = set(outputs) - OUTPUTS
        if unknown:
            raise InvalidInputError(
                f"unknown outputs {sorted(unknown)}; allowed: {sorted(OUTPUTS)}")
        set_(self, "outputs", outputs)
        if self.fixed is not None:
            fixed = np.asarray(self.fixed, dtype=bool)
            if fixed.shape != (self.n_nodes, 2):
                raise InvalidInputError(
                    f"fixed must have shape ({self.n_nodes}, 2), got {fixed.shape}")
            fixed.flags.writeable = False
            set_(self, "fixed", fixed)
        set_(self, "history_strain",
             _finite("history_strain", self.history_strain, positive=True))
        set_(self, "snapshot_strain",
             _finite("snapshot_strain", self.snapshot_strain, positive=True))
        if self.platens not in ("flat", "jaws"):
            raise InvalidInputError(f"platens must be 'flat' or 'jaws', got {self.platens!r}")
        if self.platen_width is not None:
            width = _number("platen_width", self.platen_width)
            if not width > 0:
                raise InvalidInputError(f"platen_width must be a positive width in m (inf for "
                                        f"endless platens), got {self.platen_width!r}")
            set_(self, "platen_width", width)
        if self.initial_velocity not in ("affine", "rest"):
            raise InvalidInputError(f"initial_velocity must be 'affine' or 'rest', got "
                                    f"{self.initial_velocity!r}")
        if self.damping_reference not in ("affine", "mean"):
            raise InvalidInputError(f"damping_reference must be 'affine' or 'mean', got "
                                    f"{self.damping_reference!r}")
        if self.loading is not None and not isinstance(self.loading, AdaptiveLoading):
            raise InvalidInputError(f"loading must be None (constant platen speed) or an "
                                    f"fdem.AdaptiveLoading, got {self.loading!r}")
        set_(self, "elastic_zone",
             _finite("elastic_zone", self.elastic_zone, nonnegative=True))
        set_(self, "fragment_penalty",
             _finite("fragment_penalty", self.fragment_penalty, positive=True))
        set_(self, "corner_penalty",
             _finite("corner_penalty", self.corner_penalty, nonnegative=True))
        for name in ("handover_window", "corner_window"):
            window = tuple(getattr(self, name))
            if (len(window) != 2 or not all(np.isfinite(window))
                    or not 0 < window[0] < window[1]):
                raise InvalidInputError(f"{name} must be two separations 0 < s0 < s1 (in "
                                        f"mean edge lengths), got {getattr(self, name)!r}")
            set_(self, name, (float(window[0]), float(window[1])))
        if self.loading is not None and self.elastic_zone > 0:
            raise InvalidInputError("adaptive loading watches the onset of damage, which an "
                                    "elastic zone changes: use elastic_zone=0 with it")
        if self.loading is not None and self.initial_velocity != "affine":
            raise InvalidInputError("adaptive loading starts from the affine velocity field: "
                                    "use initial_velocity='affine' with it")
        if (isinstance(self.history_points, bool)
                or not isinstance(self.history_points, int | np.integer)
                or not 2 <= self.history_points <= MAX_HISTORY_POINTS):
            raise InvalidInputError(f"history_points must be an integer from 2 to "
                                    f"{MAX_HISTORY_POINTS:,}, got {self.history_points!r}")
        set_(self, "history_points", int(self.history_points))

    def __repr__(self) -> str:
        return (f"Scene(n_triangles={self.n_triangles}, n_cohesive={self.n_cohesive}, "
                f"platen_speed={self.platen_speed:g}, damping={self.damping:g}, "
                f"friction={self.friction:g}, platens={self.platens!r})")

    # --- geometry -------------------------------------------------------------------------
    @property
    def points(self) -> np.ndarray:
        return self.mesh.points

    @property
    def triangles(self) -> np.ndarray:
        return self.mesh.triangles

    @property
    def n_nodes(self) -> int:
        return len(self.mesh.points)

    @property
    def n_triangles(self) -> int:
        return len(self.mesh.triangles)

    @property
    def n_cohesive(self) -> int:
        return self.mesh.n_cohesive if isinstance(self.mesh, CohesiveMesh) else 0

    @cached_property
    def _reference(self) -> tuple[np.ndarray, np.ndarray]:
        return reference_gradients(self.points, self.triangles)

    @property
    def areas(self) -> np.ndarray:
        return self._reference[0]

    @property
    def gradients(self) -> np.ndarray:
        return self._reference[1]

    @cached_property
    def masses(self) -> np.ndarray:
        return lumped_masses(self.points, self.triangles, self.solid.density)

    @cached_property
    def area(self) -> float:
        return float(self.areas.sum())

    @property
    def diameter(self) -> float:
        """Area-equivalent diameter ``sqrt(4 A / pi)``."""
        return math.sqrt(4.0 * self.area / math.pi)

    @property
    def y_bottom(self) -> float:
        return float(self.points[:, 1].min())

    @property
    def y_top(self) -> float:
        return float(self.points[:, 1].max())

    @property
    def height(self) -> float:
        """Initial platen gap (the particle's extent along y)."""
        return self.y_top - self.y_bottom

    @property
    def platen_half_width(self) -> float:
        """Half the width of the flat platens (m; infinite for jaws)."""
        if self.platens == "jaws":
            return math.inf
        if self.platen_width is not None:
            return 0.5 * self.platen_width
        x = self.points[:, 0]
        return 0.5 * PLATEN_WIDTH * float(x.max() - x.min())

    @property
    def jaw_radius(self) -> float:
        """Radius of the jaws (0 for flat platens): 1.5 x the half-height."""
        return 0.75 * self.height if self.platens == "jaws" else 0.0

    @cached_property
    def platen_surfaces(self) -> tuple[float, float]:
        """Initial heights of the bottom and top platen surfaces (their highest / lowest
        point for jaws), placed so that they touch the particle without penetrating it.

        Flat platens touch the lowest and highest node. A jaw touching the extreme node
        would cut the polygon's edges beside it (a 1 mm chord at the top of a 25 mm disc
        pokes 3 um into a 37.5 mm jaw), so each jaw is moved out until no node penetrates.
        """
        if self.platens == "flat":
            return self.y_bottom, self.y_top
        points = self.points[self.contact_nodes]
        radius = self.jaw_radius
        surfaces = [self.y_bottom, self.y_top]
        for side, sign in ((0, 1.0), (1, -1.0)):
            for _ in range(50):
                centre_y = surfaces[side] + sign * radius
                inside = points[:, 1] < centre_y if side == 0 else points[:, 1] > centre_y
                gaps = np.hypot(points[inside, 0] - self.x_centre,
                                points[inside, 1] - centre_y) - radius
                deepest = float(gaps.max(initial=0.0))
                if deepest <= 1e-15 * radius:
                    break
                surfaces[side] -= sign * deepest
        return surfaces[0], surfaces[1]

    @cached_property
    def unbreakable(self) -> np.ndarray:
        """(k,) True for the cohesive elements inside ``elastic_zone`` of the particle's
        lowest or highest node."""
        if not self.n_cohesive or self.elastic_zone == 0:
            return np.zeros(self.n_cohesive, dtype=bool)
        middle = self.mesh.cohesive_midpoints
        y = self.points[:, 1]
        near = np.zeros(len(middle), dtype=bool)
        for node in (int(np.argmin(y)), int(np.argmax(y))):
            near |= np.hypot(*(middle - self.points[node]).T) <= self.elastic_zone
        return near

    @cached_property
    def x_centre(self) -> float:
        """x of the area centroid (the jaws' axis)."""
        corners = self.points[self.triangles]
        return float((self.areas * corners[:, :, 0].mean(axis=1)).sum() / self.area)

    @cached_property
    def _boundary(self) -> np.ndarray:
        if isinstance(self.mesh, CohesiveMesh):
            return self.mesh.boundary_nodes
        return self.mesh.boundary_edges

    @cached_property
    def contact_nodes(self) -> np.ndarray:
        """Nodes that may touch a platen: every node on the boundary."""
        return np.unique(self._boundary)

    @cached_property
    def contact_weights(self) -> np.ndarray:
        """Tributary length of each contact node: half of each adjacent boundary edge."""
        edges = self._boundary
        lengths = np.linalg.norm(self.points[edges[:, 1]] - self.points[edges[:, 0]], axis=1)
        weights = np.zeros(self.n_nodes)
        np.add.at(weights, edges, 0.5 * lengths[:, None])
        return weights[self.contact_nodes]

    # --- fragment contact -------------------------------------------------------------------
    @property
    def has_fragment_contact(self) -> bool:
        return bool(self.fragment_contact) and self.n_cohesive > 0

    @cached_property
    def node_triangles(self) -> np.ndarray:
        """(n,) the triangle each node is a corner of (a cohesive mesh gives every triangle
        its own nodes; in a mesh without, a node's last triangle)."""
        owner = np.empty(self.n_nodes, dtype=np.int64)
        owner[self.triangles.ravel()] = np.repeat(np.arange(self.n_triangles), 3)
        return owner

    @cached_property
    def n_parts(self) -> int:
        """Separate bodies of the mesh (connected over all its cohesive elements)."""
        m = self.mesh
        if not isinstance(m, CohesiveMesh):
            return 1
        pairs = m.cohesive_triangles
        graph = sp.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])),
                              shape=(self.n_triangles, self.n_triangles))
        return int(connected_components(graph, directed=False)[0])

    @cached_property
    def triangle_corners(self) -> np.ndarray:
        """(m, 3) original-mesh nodes of each triangle's corners."""
        if not isinstance(self.mesh, CohesiveMesh):
            return np.ascontiguousarray(self.triangles, dtype=np.int64)
        return np.ascontiguousarray(self.mesh.original_node[self.triangles], dtype=np.int64)

    @property
    def handover(self) -> tuple[float, float]:
        """Separations ``(s0, s1, c0, c1)`` (m) of a shared corner's copies over which
        contact between the two triangles fades in and a failed pair's penalty fades out:
        :attr:`handover_window` and :attr:`corner_window` times the mean edge length, the
        corner window widened to start at ``2 CORNER_COMPRESSION delta_n0`` at least.

        The copies of a corner part by ``sigma / kn`` under a compression ``sigma``; a
        corner window that opened below that would put intact corner-sharing triangles in
        contact with the overlap the cohesive penalty lets them build, all at once when
        the first face frees (0.8 % of the work in the reduced stability suite's 1 mm
        Table 1 particle, ``kn h / E = 0.063``, before the floor)."""
        # in tenths of the mean edge length, the skin (the default edge window is 2 and 5
        # skins, as when it was fixed)
        s0, s1, c0, c1 = (fraction / 0.1 * self.contact_skin
                          for fraction in (*self.handover_window, *self.corner_window))
        if self.law is not None:
            scale = max(1.0, 2.0 * CORNER_COMPRESSION * self.law.delta_n0 / c0)
            c0, c1 = scale * c0, scale * c1
        return s0, s1, c0, c1

    @cached_property
    def edge_lengths(self) -> np.ndarray:
        """(m, 3) reference length of edge ``j`` (corner ``j`` to ``j + 1``) of each triangle."""
        corners = self.points[self.triangles]
        return np.linalg.norm(np.roll(corners, -1, axis=1) - corners, axis=2)

    @cached_property
    def _edge_heights(self) -> np.ndarray:
        """(m, 3) distance from each edge to the centroid, ``2 A / (3 L)`` (reference)."""
        return 2.0 * self.areas[:, None] / (3.0 * self.edge_lengths)

    @cached_property
    def fragment_contact_stiffness(self) -> np.ndarray:
        """``k_t = f kn hbar_t / 2`` per triangle (``f`` the :attr:`fragment_penalty`): with
        ``f = 1`` a straight face pressed into equilateral triangles meets the normal
        penalty ``kn`` of the cohesive elements."""
        return self.fragment_penalty * 0.5 * self.law.kn * self._edge_heights.mean(axis=1)

    @cached_property
    def fragment_vertex_stiffness(self) -> np.ndarray:
        """``k_v = gamma k_t`` per triangle (``gamma`` the :attr:`corner_penalty`), Pa: a
        contactor node at depth ``d`` inside the triangle meets the force ``k_v d``."""
        return self.corner_penalty * self.fragment_contact_stiffness

    @cached_property
    def fragment_contact_penalty(self) -> np.ndarray:
        """Largest normal penalty per unit length ``k_t / h`` of each triangle's edges."""
        return self.fragment_contact_stiffness / self._edge_heights.min(axis=1)

    @cached_property
    def contact_skin(self) -> float:
        """Margin of the fragment-contact candidate list: a tenth of the mean edge length."""
        return 0.1 * float(self.edge_lengths.mean())

    # --- loading and numerics -------------------------------------------------------------
    @property
    def damping_coefficient(self) -> float:
        """Mass-proportional coefficient ``alpha = 2 damping pi c_p / H`` (1/s)."""
        return 2.0 * self.damping * math.pi * self.solid.p_wave_speed / self.height

    @property
    def fundamental_period(self) -> float:
        """Period ``2 H / c_p`` of the first compressional mode between the platens (s)."""
        return 2.0 * self.height / self.solid.p_wave_speed

    @property
    def damping_time(self) -> float:
        """Averaging time of the "mean" damping reference: the fundamental period
        (0 for the "affine" reference)."""
        if self.damping_reference == "affine":
            return 0.0
        return self.fundamental_period

    @cached_property
    def time_step(self) -> TimeStep:
        """The stable limit and the step used; refuses a user step above the limit."""
        step = stable_time_step(self)
        if step.forced and step.dt > step.limit and not self.force_dt:
            raise UnstableTimeStepError(
                f"dt = {step.dt:.4g} s is above the stable limit {step.limit:.4g} s of this "
                f"scene (limited by the {step.limiting} term); use dt <= {step.limit:.4g} s, "
                "or leave dt unset to get safety x limit, or pass force_dt=True to run "
                "anyway (the energy guard will stop it)")
        return step

    @cached_property
    def stiffness_ratio(self) -> float:
        """Static stiffness the cohesive penalty leaves the particle (1 without cohesive)."""
        if not self.n_cohesive:
            return 1.0
        return stiffness_ratio(self.mesh, self.solid, self.law)

    @cached_property
    def free(self) -> np.ndarray:
        """(n, 2) 1.0 for free and 0.0 for fixed degrees of freedom."""
        if self.fixed is None:
            return np.ones((self.n_nodes, 2))
        return (~self.fixed).astype(np.float64)

    @cached_property
    def force_slots(self) -> tuple[np.ndarray, np.ndarray]:
        """CSR (ptr, rows) of the force rows each node sums, in the row-major numbering
        (triangle ``t`` rows ``3 t + a``, cohesive element ``k`` rows ``R_c + 4 k + r``,
        then the platen contacts) of :mod:`studies.verification.numpy_step`."""
        tri = self.triangles.ravel()
        nodes = [tri]
        rows = [np.arange(len(tri))]
        row = len(tri)
        if self.n_cohesive:
            m = self.mesh
            coh = np.column_stack([m.cohesive_side_a, m.cohesive_side_b]).ravel()
            nodes.append(coh)
            rows.append(row + np.arange(len(coh)))
            row += len(coh)
        nodes.append(self.contact_nodes)
        rows.append(row + np.arange(len(self.contact_nodes)))
        nodes = np.concatenate(nodes)
        rows = np.concatenate(rows)
        order = np.lexsort((rows, nodes))
        ptr = np.zeros(self.n_nodes + 1, dtype=np.int64)
        np.cumsum(np.bincount(nodes, minlength=self.n_nodes), out=ptr[1:])
        return ptr, rows[order].astype(np.int64)

    @cached_property
    def force_table(self) -> np.ndarray:
        """Fixed-width (n, s) int32 rows of the solver's force buffer that each node sums,
        padded with the zero row.

        The buffer is component-major (2, rows) (:mod:`fdem.kernels.step`): row
        ``a m + t`` for corner ``a`` of triangle ``t``, ``R_c + r n_k + k`` for node ``r``
        of cohesive element ``k``, ``R_p + j`` for platen contact ``j``. A node sums its
        rows in the order of :attr:`force_slots`. In a corner-major mesh
        (:func:`fdem.kernels.triangle.corner_major`) node ``i``'s triangle row is row
        ``i``, which the solver adds first without the table: the table leaves it out.

        A cohesive element before onset writes only the forces on its side-A nodes (rows
        ``r = 0, 1``), and side B's are their negatives: a side-B node's entry is
        ``~(R_c + r n_k + k)`` (negative), the row read negated. The solver points it to
        the node's own row ``R_c + (r + 2) n_k + k`` once the element is past onset
        (:func:`fdem.kernels.step.advance`), so it changes a copy of this table.
        """
        ptr, rows = self.force_slots
        m, n_k = self.n_triangles, self.n_cohesive
        if corner_major(self.triangles, self.n_nodes):
            # each node's first row is its triangle's, row = node: the solver adds it
            # without the table
            ptr = ptr - np.arange(len(ptr))
            rows = rows[rows >= 3 * m]
        counts = np.diff(ptr)
        width = max(1, int(counts.max()))
        r_c = 3 * m
        r_p = r_c + 4 * n_k
        triangle = rows < r_c
        cohesive = ~triangle & (rows < r_p)
        mapped = rows.copy()
        mapped[triangle] = (rows[triangle] % 3) * m + rows[triangle] // 3
        local = rows[cohesive] - r_c
        mapped[cohesive] = r_c + (local % 4) * n_k + local // 4
        side_b = np.zeros(len(rows), dtype=bool)
        side_b[cohesive] = local % 4 >= 2
        mapped[side_b] = ~(mapped[side_b] - 2 * n_k)
        table = np.full((self.n_nodes, width), self.buffer_rows - 1, dtype=np.int32)
        position = np.arange(len(rows)) - np.repeat(ptr[:-1], counts)
        nodes = np.repeat(np.arange(self.n_nodes), counts)
        table[nodes, position] = mapped
        return table

    @property
    def buffer_rows(self) -> int:
        """Rows of the force buffer; the last one is never written (zero padding)."""
        return 3 * self.n_triangles + 4 * self.n_cohesive + len(self.contact_nodes) + 1

    def describe(self) -> dict:
        """JSON-ready parameters of the scene (the mesh arrays are stored beside them)."""
        return {
            "solid": asdict(self.solid),
            "law": None if self.law is None else asdict(self.law),
            "cohesive": self.n_cohesive > 0,
            "platen_speed": self.platen_speed,
            "platen_penalty": self.platen_penalty,
            "damping": self.damping,
            "friction": self.friction,
            "fragment_friction": self.fragment_friction,
            "stop": asdict(self.stop),
            "safety": self.safety,
            "dt": self.dt,
            "force_dt": self.force_dt,
            "energy_tolerance": self.energy_tolerance,
            "outputs": list(self.outputs),
            "fixed": None if self.fixed is None else "stored",
            "history_points": self.history_points,
            "history_strain": self.history_strain,
            "snapshot_strain": self.snapshot_strain,
            "platens": self.platens,
            "platen_width": self.platen_width,
            "initial_velocity": self.initial_velocity,
            "damping_reference": self.damping_reference,
            "fragment_contact": self.fragment_contact,
            "handover_window": list(self.handover_window),
            "corner_window": list(self.corner_window),
            "fragment_penalty": self.fragment_penalty,
            "corner_penalty": self.corner_penalty,
            "elastic_zone": self.elastic_zone,
            "loading": None if self.loading is None else self.loading.describe(),
            "info": self.info,
        }


def _prebuilt_mesh_size(mesh, mesh_size) -> float:
    """The mesh size of a pre-built mesh: the size it was made at if it records one
    (:attr:`TriMesh.size`), else its median edge length; or ``mesh_size`` if that lies
    within :data:`MESH_SIZE_RANGE` of it."""
    if mesh.size is not None:
        reference, what = mesh.size, "the size it was meshed at"
    else:
        tri = mesh.merged() if isinstance(mesh, CohesiveMesh) else mesh
        reference, what = float(np.median(tri.edge_lengths)), "its median edge"
    if mesh_size is None:
        return reference
    h = _finite("mesh_size", mesh_size, positive=True)
    low, high = MESH_SIZE_RANGE
    if not low * reference <= h <= high * reference:
        raise InvalidInputError(
            f"mesh_size {h:.4g} m does not describe this mesh, whose size is {reference:.4g} m "
            f"({what}); give a size within {low:g}-{high:g} times that, or none (that size "
            "is then used)")
    return h


def compression_scene(
    particle,
    material: Rock = SANDSTONE,
    mesh_size: float | None = None,
    *,
    platen_speed: float = PLATEN_SPEED,
    damping: float = DAMPING,
    friction: float = PLATEN_FRICTION,
    fragment_friction: float = 0.0,
    stop: Stop = DEFAULT_STOP,
    outputs: tuple[str, ...] = (),
    cohesive: bool = True,
    cohesive_penalty: str | float = "table",
    platen_penalty: float | None = None,
    safety: float = SAFETY,
    dt: float | None = None,
    force_dt: bool = False,
    energy_tolerance: float = 0.05,
    history_points: int = 1000,
    snapshot_strain: float = 2e-4,
    platens: str = "flat",
    platen_width: float | None = None,
    initial_velocity: str = "affine",
    damping_reference: str = "mean",
    fragment_contact: bool = True,
    handover_window: tuple[float, float] = (0.2, 0.5),
    corner_window: tuple[float, float] = (0.02, 0.1),
    fragment_penalty: float = FRAGMENT_PENALTY,
    corner_penalty: float = CORNER_PENALTY,
    elastic_zone: float = 0.0,
    loading: AdaptiveLoading | None = None,
    mesh_options: dict | None = None,
) -> Scene:
    """A particle compressed between two rigid flat platens.

    Parameters
    ----------
    particle : (N, 2) array, TriMesh or CohesiveMesh
        A closed contour in metres (meshed with gmsh at ``mesh_size``), or a mesh.
    mesh_size : float, optional
        Mesh size h (m): of the contour's mesh (default :data:`MESH_SIZE`, 1 mm), and the h
        of the platen penalty and of a mesh-objective cohesive penalty. For a pre-built
        mesh the default is the size it was made at (``TriMesh.size``, set by
        :func:`mesh_contour`) or, if it records none, its median edge length; a given size
        must lie within :data:`MESH_SIZE_RANGE` (0.7-1.4) times that.
    material : Rock
        :data:`fdem.SANDSTONE` (Table 1 of seed 003) by default.
    cohesive : bool
        Insert cohesive elements on every internal edge (False: an intact elastic body).
    cohesive_penalty : "table" or float
        "table" keeps the material's kn and ks; a number ``alpha`` sets the mesh-objective
        ``kn = alpha E / h`` (h the mesh size), ks in the material's ratio.
    platen_penalty : float, optional
        Contact stiffness per unit length (Pa/m); default ``E / ((1 - nu^2) h)``, which
        keeps the penetration below about 1 % of h at the contact stresses of crushing.

    platen_speed : float
        Top platen speed, m/s. The default (:data:`PLATEN_SPEED`, 0.03 m/s), at the other
        defaults, peaks within 2 % of a converged slower reference on the 50 mm disc and
        two Table 2 particles, within the spread over perturbed meshes; on the angular
        Rd=0.5 particle it reads the peak 7 % high (``python -m studies defaults``,
        ``docs/accuracy/defaults/defaults.md``).

    The other parameters are those of :class:`Scene`; every crushing default is read
    from :data:`DEFAULTS`.
    """
    if not isinstance(material, Rock):
        raise InvalidInputError(f"material must be an fdem.Rock (fdem.SANDSTONE, say), got "
                                f"{type(material).__name__}")
    if isinstance(particle, TriMesh | CohesiveMesh):
        if mesh_options:
            raise InvalidInputError("mesh_options apply to a contour; the particle is a mesh "
                                    "already")
        h = _prebuilt_mesh_size(particle, mesh_size)
        mesh = particle
        if isinstance(particle, TriMesh) and cohesive:
            mesh = insert_cohesive(particle)
    else:
        h = _finite("mesh_size", MESH_SIZE if mesh_size is None else mesh_size, positive=True)
        tri = mesh_contour(particle, h, **(mesh_options or {}))
        mesh = insert_cohesive(tri) if cohesive else tri
    law = material.cohesive
    if cohesive_penalty != "table":
        law = law.mesh_objective(material.solid.E, h, _finite("cohesive_penalty",
                                                              cohesive_penalty, positive=True))
    if platen_penalty is None:
        platen_penalty = material.solid.plane_strain_modulus / h
    return Scene(
        mesh=mesh, solid=material.solid, law=law if isinstance(mesh, CohesiveMesh) else None,
        platen_speed=platen_speed, platen_penalty=platen_penalty, stop=stop, damping=damping,
        friction=friction, fragment_friction=fragment_friction, safety=safety, dt=dt,
        force_dt=force_dt,
        energy_tolerance=energy_tolerance, outputs=outputs, history_points=history_points,
        initial_velocity=initial_velocity, damping_reference=damping_reference, platens=platens,
        platen_width=platen_width,
        snapshot_strain=snapshot_strain, fragment_contact=fragment_contact,
        handover_window=handover_window, corner_window=corner_window,
        fragment_penalty=fragment_penalty, corner_penalty=corner_penalty,
        elastic_zone=elastic_zone, loading=loading,
        info={"mesh_size": h, "cohesive_penalty": cohesive_penalty},
    )
