"""A crushing test as a frozen description: the particle and the items around it.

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
from dataclasses import asdict, dataclass, field
from functools import cached_property

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from ..cohesive import CohesiveMesh
from ..errors import InvalidInputError, UnstableTimeStepError
from ..kernels.triangle import reference_gradients
from ..linear import lumped_masses, stiffness_ratio
from ..materials import CohesiveLaw, Elastic
from ..mesh import TriMesh
from ..timestep import TimeStep, stable_time_step
from .base import Item, _finite
from .items import (
    DEFAULT_STOP,
    ITEMS,
    PLATEN_WIDTH,
    Damping,
    FragmentContact,
    Loading,
    Numerics,
    Platens,
    Recording,
    Stop,
)
from .layout import ForceLayout

__all__ = ["Scene"]

#: Compression, in units of ``tn0``, under which the copies of a corner may part
#: elastically (by ``sigma / kn``, ``CORNER_COMPRESSION delta_n0``) before the corner window
#: opens: the window starts at twice that at least (:attr:`Scene.handover`).
CORNER_COMPRESSION = 15.0


@dataclass(frozen=True, eq=False)
class Scene(ForceLayout):
    """A particle between two rigid platens: everything a run needs, nothing more.

    The particle is its mesh, the rock's solid and cohesive law and an elastic zone; the
    rest is one of each item of :mod:`fdem.scene.items`, which documents its options.

    Parameters
    ----------
    mesh : CohesiveMesh or TriMesh
        The particle; a :class:`TriMesh` is an intact body without cohesive elements.
    solid : Elastic
    law : CohesiveLaw or None
        Required when ``mesh`` has cohesive elements.
    platens : Platens
        Their ``stiffness`` must be set (:func:`~fdem.compression_scene` derives it).
    loading : Loading
    contact : FragmentContact
    damping : Damping
    numerics : Numerics
    recording : Recording
    stop : Stop
    elastic_zone : float
        Cohesive elements whose reference midpoint lies within this distance (m) of the
        particle's lowest or highest node (where the platens first touch) neither damage
        nor fail. 0 (the default) leaves every element to the law. A diagnostic, not in
        seed 003: a Brazilian split is valid only when it starts at the centre, and under
        rigid jaws the seed 003 law cracks the contact zone first (docs/validation/measurements.md).
        Adaptive loading watches the onset of damage, which an elastic zone changes: the
        two do not go together.
    fixed : (n, 2) bool array, optional
        Degrees of freedom held at zero velocity (for verification scenes).
    info : dict
        Free JSON-ready notes (the builder records the mesh size and the cohesive penalty).
    """

    mesh: CohesiveMesh | TriMesh
    solid: Elastic
    law: CohesiveLaw | None
    platens: Platens
    loading: Loading = Loading()
    contact: FragmentContact = FragmentContact()
    damping: Damping = Damping()
    numerics: Numerics = Numerics()
    recording: Recording = Recording()
    stop: Stop = DEFAULT_STOP
    elastic_zone: float = 0.0
    fixed: np.ndarray | None = None
    info: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.mesh, CohesiveMesh | TriMesh):
            raise InvalidInputError(
                f"mesh must be a CohesiveMesh or TriMesh, got {type(self.mesh)}")
        if not isinstance(self.solid, Elastic):
            raise InvalidInputError(f"solid must be an fdem.Elastic, got {type(self.solid)}")
        if self.n_cohesive and not isinstance(self.law, CohesiveLaw):
            raise InvalidInputError("a mesh with cohesive elements needs a CohesiveLaw")
        for item in ITEMS:
            value = getattr(self, item.key)
            if not isinstance(value, item):
                raise InvalidInputError(f"{item.key} must be an fdem.{item.__name__}, got "
                                        f"{value!r} (fdem.{item.__name__}(...) with the "
                                        f"fields {', '.join(item.kinds())})")
        if self.platens.stiffness is None:
            raise InvalidInputError("Platens.stiffness must be set in a Scene (Pa/m); "
                                    "fdem.compression_scene sets E / ((1 - nu^2) h)")
        set_ = object.__setattr__
        set_(self, "elastic_zone",
             _finite("elastic_zone", self.elastic_zone, nonnegative=True))
        if self.loading.adaptive is not None and self.elastic_zone > 0:
            raise InvalidInputError("adaptive loading watches the onset of damage, which an "
                                    "elastic zone changes: use elastic_zone=0 with it")
        if self.fixed is not None:
            fixed = np.asarray(self.fixed, dtype=bool)
            if fixed.shape != (self.n_nodes, 2):
                raise InvalidInputError(
                    f"fixed must have shape ({self.n_nodes}, 2), got {fixed.shape}")
            fixed.flags.writeable = False
            set_(self, "fixed", fixed)

    @property
    def items(self) -> tuple[Item, ...]:
        """The scene's items, in the order of :data:`fdem.scene.items.ITEMS`."""
        return tuple(getattr(self, item.key) for item in ITEMS)


    def __repr__(self) -> str:
        return (f"Scene(n_triangles={self.n_triangles}, n_cohesive={self.n_cohesive}, "
                f"speed={self.loading.speed:g}, damping={self.damping.ratio:g}, "
                f"friction={self.platens.friction:g}, platens={self.platens.kind!r})")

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
        if self.platens.kind == "jaws":
            return math.inf
        if self.platens.width is not None:
            return 0.5 * self.platens.width
        x = self.points[:, 0]
        return 0.5 * PLATEN_WIDTH * float(x.max() - x.min())

    @property
    def jaw_radius(self) -> float:
        """Radius of the jaws (0 for flat platens): 1.5 x the half-height."""
        return 0.75 * self.height if self.platens.kind == "jaws" else 0.0

    @cached_property
    def platen_surfaces(self) -> tuple[float, float]:
        """Initial heights of the bottom and top platen surfaces (their highest / lowest
        point for jaws), placed so that they touch the particle without penetrating it.

        Flat platens touch the lowest and highest node. A jaw touching the extreme node
        would cut the polygon's edges beside it (a 1 mm chord at the top of a 25 mm disc
        pokes 3 um into a 37.5 mm jaw), so each jaw is moved out until no node penetrates.
        """
        if self.platens.kind == "flat":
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
        return self.contact.on and self.n_cohesive > 0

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
        :attr:`FragmentContact.edge_window` and ``corner_window`` times the mean edge length, the
        corner window widened to start at ``2 CORNER_COMPRESSION delta_n0`` at least.

        The copies of a corner part by ``sigma / kn`` under a compression ``sigma``; a
        corner window that opened below that would put intact corner-sharing triangles in
        contact with the overlap the cohesive penalty lets them build, all at once when
        the first face frees (measured: ``docs/validation/measurements.md``)."""
        # in tenths of the mean edge length, the skin (the default edge window is 2 and 5
        # skins, as when it was fixed)
        s0, s1, c0, c1 = (fraction / 0.1 * self.contact_skin
                          for fraction in (*self.contact.edge_window, *self.contact.corner_window))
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
        """``k_t = f kn hbar_t / 2`` per triangle (``f`` the
        :attr:`FragmentContact.face_factor`): with ``f = 1`` a straight face pressed into
        equilateral triangles meets the normal penalty ``kn`` of the cohesive elements."""
        return self.contact.face_stiffness(self.law.kn, self._edge_heights)

    @cached_property
    def fragment_vertex_stiffness(self) -> np.ndarray:
        """``k_v = gamma k_t`` per triangle (``gamma`` the
        :attr:`FragmentContact.corner_factor`), Pa: a contactor node at depth ``d`` inside
        the triangle meets the force ``k_v d``."""
        return self.contact.corner_factor * self.fragment_contact_stiffness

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
        return 2.0 * self.damping.ratio * math.pi * self.solid.p_wave_speed / self.height

    @property
    def fundamental_period(self) -> float:
        """Period ``2 H / c_p`` of the first compressional mode between the platens (s)."""
        return 2.0 * self.height / self.solid.p_wave_speed

    @property
    def damping_time(self) -> float:
        """Averaging time of the "mean" damping reference: the fundamental period
        (0 for the "affine" reference)."""
        if self.damping.reference == "affine":
            return 0.0
        return self.fundamental_period

    @cached_property
    def time_step(self) -> TimeStep:
        """The stable limit and the step used; refuses a user step above the limit."""
        step = stable_time_step(self)
        if step.forced and step.dt > step.limit and not self.numerics.force_dt:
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

    def describe(self) -> dict:
        """JSON-ready parameters of the scene, one table per item (the mesh arrays and
        ``fixed`` are stored beside them)."""
        return {
            "solid": asdict(self.solid),
            "law": None if self.law is None else asdict(self.law),
            "cohesive": self.n_cohesive > 0,
            "elastic_zone": self.elastic_zone,
            "fixed": None if self.fixed is None else "stored",
            **{item.key: item.describe() for item in self.items},
            "info": self.info,
        }

    @classmethod
    def from_description(cls, description: dict, mesh, fixed=None) -> Scene:
        """The scene of :meth:`describe` on ``mesh`` (without remeshing)."""
        return cls(
            mesh=mesh, solid=Elastic(**description["solid"]),
            law=None if description["law"] is None else CohesiveLaw(**description["law"]),
            **{item.key: item.from_description(description[item.key]) for item in ITEMS},
            elastic_zone=description["elastic_zone"], fixed=fixed, info=description["info"])
