"""Breakage measures of one crushing result, in the units population-balance and DEM
breakage models read.

Pure functions on arrays; :func:`breakage_path` and :func:`measures_of` assemble them
from a :class:`fdem.Result`. Everything is 2D per unit thickness, and no thickness is
assumed: an energy per unit thickness (J/m) over the mass per unit thickness
``rho A`` (kg/m) is a specific energy in J/kg, a perimeter (m) over ``rho A`` a specific
surface in m^2/kg.

Definitions
-----------
specific energy
    ``E / (rho A)``, J/kg, of a history column (platen work, elastic energy = strain +
    cohesive elastic, fracture = G_I + G_II, damping, friction = platen + fragment
    friction). 1 kWh/t = 3600 J/kg (:data:`J_PER_KG_PER_KWH_PER_T`).
specific fracture energy
    The platen work per unit mass up to the first major peak: Tavares' definition of the
    energy a particle absorbs before it breaks (Tavares & King 1998, *Int. J. Miner.
    Process.* 54), the quantity the breakage-probability models of Vogel & Peukert and of
    Tavares take. Reading a slow compression between platens as an impact is an
    assumption of whoever feeds it to an impact model: the platens here load
    quasi-statically (``docs/theory.md``).
size of a piece
    ``"area_equivalent"``: ``sqrt(4 A / pi)``; ``"min_feret"``: the smallest caliper
    width of the piece's convex hull (reference geometry), the closer analogue of the
    square aperture a piece passes on a sieve. The parent's size is measured the same
    way on the whole particle.
passing
    The mass (area) fraction of the pieces whose size is smaller than an aperture ``x``;
    a piece of exactly ``x`` is retained, as on a sieve of that aperture. Every piece
    counts (those below the fragment threshold and ejected ones): the fractions sum to
    one.
t_n
    The passing fraction at ``x = d0 / n`` (JKMRC; ``d0`` the parent's size), a fraction
    in [0, 1] (times 100 for the usual per cent). A size the mesh cannot resolve, below
    :data:`MESH_FLOOR` elements across, gives NaN, never a number: at 50 mm and 1 mm
    that is t25, t50 and t75.
new surface and specific surface
    Each failed cohesive element opens two faces of its reference length, so the new
    surface is ``2 sum l_e`` over the failed elements; ``S = (P0 + new) / (rho A)``, with
    ``P0`` the particle's perimeter, and ``S / S0 = 1 + new / P0`` (a disc split along
    one diameter: ``1 + 2 / pi``). The energy per new surface is the fracture energy
    over the new surface, J/m^2.
loading stiffness
    The secant slope of the mean platen force against the platen displacement between
    the first samples at which the force reaches 10 % and 50 % of the first major peak
    (linearly interpolated), N/m per m: what an impact model needs to share the energy
    between the particle and what hits it.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from ..errors import InvalidInputError

__all__ = ["J_PER_KG_PER_KWH_PER_T", "MESH_FLOOR", "SIZE_MEASURES", "T_FAMILY",
           "BreakageRow", "breakage_path", "loading_stiffness", "measures_of",
           "min_feret_width", "new_surface", "parent_size", "passing", "perimeter",
           "piece_sizes", "specific_energies", "specific_energy", "specific_surface",
           "t_family", "t_n"]

#: J/kg in one kWh/t (3.6e6 J / 1000 kg).
J_PER_KG_PER_KWH_PER_T = 3600.0
#: Elements across below which a size is not resolved by the mesh (t_n gives NaN).
MESH_FLOOR = 3.0
#: The t_n family reported (t2, t4, t10, t25, t50, t75).
T_FAMILY = (2, 4, 10, 25, 50, 75)
#: Named size measures of a piece.
SIZE_MEASURES = ("area_equivalent", "min_feret")


def _positive(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating) \
            or not math.isfinite(value) or value <= 0:
        raise InvalidInputError(f"{name} must be a positive finite number, got {value!r}")
    return float(value)


def _points(points, minimum: int = 1) -> np.ndarray:
    try:
        points = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError("points must be an (n, 2) array of numbers") from None
    if points.ndim != 2 or points.shape[1] != 2 or len(points) < minimum \
            or not np.all(np.isfinite(points)):
        raise InvalidInputError(f"points must be an (n, 2) array of at least {minimum} "
                                f"finite points, got shape {points.shape}")
    return points


def _mesh(points, triangles) -> tuple[np.ndarray, np.ndarray]:
    points = _points(points, 3)
    try:
        triangles = np.asarray(triangles)
    except (TypeError, ValueError):
        raise InvalidInputError("triangles must be an (m, 3) array of node indices") from None
    if triangles.ndim != 2 or triangles.shape[1] != 3 or not len(triangles) \
            or not np.issubdtype(triangles.dtype, np.integer) \
            or triangles.min() < 0 or triangles.max() >= len(points):
        raise InvalidInputError(f"triangles must be an (m, 3) array of indices of the "
                                f"{len(points)} points, got shape {triangles.shape}")
    return points, triangles


def _result(result):
    from ..result import Result

    if not isinstance(result, Result):
        raise InvalidInputError(f"result must be an fdem.Result, got {type(result).__name__}")
    return result


def _nonnegative(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating) \
            or not math.isfinite(value) or value < 0:
        raise InvalidInputError(f"{name} must be a finite number >= 0, got {value!r}")
    return float(value)


def specific_energy(energy, density: float, area: float):
    """``energy / (density area)``: J/m over kg/m = J/kg (arrays pass through)."""
    return np.asarray(energy, dtype=np.float64) / (_positive("density", density)
                                                   * _positive("area", area))


def specific_energies(history: dict, density: float, area: float, sample: int = -1) -> dict:
    """Specific energies (J/kg) at history ``sample``: ``platen_work``, ``elastic``
    (strain + cohesive elastic), ``fracture`` (G_I + G_II), ``damping`` and
    ``friction`` (platen + fragment friction)."""
    if not isinstance(history, dict) or "time" not in history:
        raise InvalidInputError("history must be a result's history (a dict of columns)")
    count = len(history["time"])
    if isinstance(sample, bool) or not isinstance(sample, int | np.integer) \
            or not -count <= sample < count:
        raise InvalidInputError(f"sample must be an integer index of the {count} history "
                                f"samples, got {sample!r}")

    def column(name):
        return float(history[name][sample]) if name in history else 0.0

    energies = {"platen_work": column("external_work"),
                "elastic": column("strain") + column("cohesive_elastic"),
                "fracture": column("fracture_I") + column("fracture_II"),
                "damping": column("damping"),
                "friction": column("friction") + column("fragment_friction")}
    return {name: float(specific_energy(value, density, area))
            for name, value in energies.items()}


def min_feret_width(points) -> float:
    """The smallest caliper width of the convex hull of ``points`` ((n, 2), m).

    A convex polygon's minimum width is attained with a caliper flush with one of its
    edges (rotating calipers), so it is the least, over the hull's edges, of the hull's
    extent along the edge's normal."""
    points = _points(points, 3)
    try:
        hull = points[ConvexHull(points).vertices]
    except QhullError:  # collinear: no area, no width
        return 0.0
    edges = np.roll(hull, -1, axis=0) - hull
    normals = np.stack([-edges[:, 1], edges[:, 0]], axis=1)
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    extent = hull @ normals.T  # (vertices, edges)
    return float(np.min(extent.max(axis=0) - extent.min(axis=0)))


def piece_sizes(points, triangles, labels, areas, measure: str = "area_equivalent"):
    """The size of every piece ((n_pieces,), m) under ``measure`` (:data:`SIZE_MEASURES`):
    ``labels`` the piece of each triangle, ``areas`` each piece's area."""
    if measure not in SIZE_MEASURES:
        raise InvalidInputError(f"measure must be one of {SIZE_MEASURES}, got {measure!r}")
    points, triangles = _mesh(points, triangles)
    areas = np.asarray(areas, dtype=np.float64)
    labels = np.asarray(labels)
    if areas.ndim != 1 or not np.all(areas >= 0) or labels.shape != (len(triangles),) \
            or not np.issubdtype(labels.dtype, np.integer) or labels.min() < 0 \
            or labels.max() >= len(areas):
        raise InvalidInputError("labels must give each triangle a piece of areas, and the "
                                "areas must be >= 0")
    if measure == "area_equivalent":
        return np.sqrt(4.0 * areas / math.pi)
    order = np.argsort(labels, kind="stable")
    bounds = np.searchsorted(labels[order], np.arange(len(areas) + 1))
    sizes = np.empty(len(areas))
    for piece in range(len(areas)):
        owned = triangles[order[bounds[piece]:bounds[piece + 1]]]
        sizes[piece] = min_feret_width(points[np.unique(owned)])
    return sizes


def parent_size(points, triangles, measure: str = "area_equivalent") -> float:
    """The whole particle's size under ``measure`` (the ``d0`` of :func:`t_n`)."""
    points, triangles = _mesh(points, triangles)
    corners = points[triangles]
    e1, e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    area = 0.5 * float(np.sum(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]))
    labels = np.zeros(len(triangles), dtype=np.int64)
    return float(piece_sizes(points, triangles, labels, [area], measure)[0])


def passing(sizes, areas, aperture) -> np.ndarray | float:
    """Mass (area) fraction of the pieces smaller than ``aperture`` (a piece of exactly
    the aperture is retained); ``aperture`` a number or an array."""
    try:
        sizes = np.asarray(sizes, dtype=np.float64)
        areas = np.asarray(areas, dtype=np.float64)
        aperture = np.asarray(aperture, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError("sizes, areas and aperture must be numbers") from None
    if sizes.shape != areas.shape or sizes.ndim != 1 or not len(sizes) \
            or not np.all(np.isfinite(sizes)) or not np.all(areas >= 0):
        raise InvalidInputError("sizes and areas must be 1D arrays of the same length, "
                                "finite sizes and areas >= 0")
    total = areas.sum()
    if not total > 0 or not math.isfinite(total):
        raise InvalidInputError("the pieces' areas must sum to a positive finite area")
    if not np.all(np.isfinite(aperture)) or np.any(aperture < 0):
        raise InvalidInputError("aperture must be finite and >= 0")
    fraction = (areas[None, :] * (sizes[None, :] < aperture.reshape(-1, 1))).sum(axis=1)
    fraction = fraction / total
    return float(fraction[0]) if aperture.ndim == 0 else fraction.reshape(aperture.shape)


def t_n(sizes, areas, d0: float, n: float, floor: float = 0.0) -> float:
    """``t_n``: the fraction passing ``d0 / n``; NaN if ``d0 / n`` is below ``floor``
    (the mesh floor, :data:`MESH_FLOOR` times the element size)."""
    d0 = _positive("d0", d0)
    n = _positive("n", n)
    floor = _nonnegative("floor", floor)
    if d0 / n < floor:
        return float("nan")
    return float(passing(sizes, areas, d0 / n))


def t_family(sizes, areas, d0: float, floor: float = 0.0, family=T_FAMILY) -> dict:
    """``{"t2": ..., "t4": ..., ...}``: :func:`t_n` for each n of ``family``."""
    return {f"t{n:g}": t_n(sizes, areas, d0, n, floor) for n in family}


def perimeter(points, triangles, cohesive_lengths) -> float:
    """The particle's perimeter (m): the triangles' edges less both sides of every
    internal edge (each internal edge carries one cohesive element)."""
    points, triangles = _mesh(points, triangles)
    corners = points[triangles]
    edges = np.linalg.norm(np.roll(corners, -1, axis=1) - corners, axis=2)
    return float(edges.sum() - 2.0 * np.sum(cohesive_lengths))


def new_surface(cohesive_lengths, failed) -> float:
    """The new surface (m per unit thickness): two faces of each failed element."""
    lengths = np.asarray(cohesive_lengths, dtype=np.float64)
    failed = np.asarray(failed)
    if failed.dtype != bool:
        raise InvalidInputError(f"failed must be a boolean array, got {failed.dtype}")
    if failed.shape != lengths.shape or lengths.ndim != 1:
        raise InvalidInputError(f"failed must have {len(lengths)} entries, got shape "
                                f"{failed.shape}")
    return 2.0 * float(lengths[failed].sum())


def specific_surface(perimeter0: float, new: float, density: float, area: float) -> float:
    """``S = (P0 + new) / (rho A)`` (m^2/kg)."""
    return float(specific_energy(_positive("perimeter0", perimeter0)
                                 + _nonnegative("new", new), density, area))


def loading_stiffness(displacement, force, peak_index: int, low: float = 0.1,
                      high: float = 0.5) -> float:
    """Secant slope (N/m per m) of ``force`` against ``displacement`` between the first
    samples at which the force reaches ``low`` and ``high`` of its value at
    ``peak_index``, each point linearly interpolated between the samples around it."""
    try:
        u = np.asarray(displacement, dtype=np.float64)
        f = np.asarray(force, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError("displacement and force must be arrays of numbers") from None
    if u.shape != f.shape or u.ndim != 1 or not np.all(np.isfinite(u)) \
            or not np.all(np.isfinite(f)):
        raise InvalidInputError("displacement and force must be finite 1D arrays of one "
                                "length")
    if isinstance(peak_index, bool) or not isinstance(peak_index, int | np.integer) \
            or not isinstance(low, int | float) or not isinstance(high, int | float) \
            or not 0 <= peak_index < len(f) or not 0.0 <= low < high <= 1.0:
        raise InvalidInputError(f"need 0 <= peak_index < {len(f)} and 0 <= low < high <= 1, "
                                f"got {peak_index}, {low}, {high}")
    peak = f[peak_index]
    if not peak > 0:
        raise InvalidInputError("the force at the peak must be positive")

    def crossing(level):
        target = level * peak
        i = int(np.argmax(f[:peak_index + 1] >= target))
        if i == 0:
            return u[0]
        w = (target - f[i - 1]) / (f[i] - f[i - 1])
        return u[i - 1] + w * (u[i] - u[i - 1])

    u_low, u_high = crossing(low), crossing(high)
    if not u_high > u_low:
        return float("nan")
    return float((high - low) * peak / (u_high - u_low))


class BreakageRow(NamedTuple):
    """One row of a breakage path."""

    sample: int
    strain: float  # platen strain
    specific_energy: float  # platen work per unit mass so far, J/kg
    t10: float
    surface_ratio: float  # S / S0
    n_fragments: int


def _cohesive_mesh(result):
    """The result's cohesive mesh (the breakage measures need cracks to measure)."""
    mesh = result.scene.mesh
    if not hasattr(mesh, "cohesive_lengths"):
        raise InvalidInputError("breakage measures need a result on a cohesive mesh "
                                "(fdem.insert_cohesive); this one is an intact body")
    return mesh


def _floor(result, mesh) -> float:
    """:data:`MESH_FLOOR` times the scene's mesh size (its builder's, else the median
    edge length)."""
    size = (result.scene.info or {}).get("mesh_size")
    return MESH_FLOOR * float(size if size else np.median(mesh.cohesive_lengths))


def _sizes_of(result, pieces, measure):
    mesh = result.scene.mesh
    return piece_sizes(mesh.points, mesh.triangles, pieces.labels, pieces.areas, measure)


def breakage_path(result, samples=None, measure: str = "area_equivalent") -> list:
    """:class:`BreakageRow` at each of ``samples`` (history indices; default the first
    sample at or past each of 1, 2, 5, 10 and 15 % platen strain that the run reached,
    and the first major peak's), in increasing order."""
    history = _result(result).history
    height = result.scene.height
    if measure not in SIZE_MEASURES:
        raise InvalidInputError(f"measure must be one of {SIZE_MEASURES}, got {measure!r}")
    if samples is not None:
        samples = list(samples) if not isinstance(samples, str | bytes) else [samples]
        count = len(history["time"])
        if any(isinstance(s, bool) or not isinstance(s, int | np.integer)
               or not -count <= s < count for s in samples):
            raise InvalidInputError(f"samples must be integer indices of the {count} history "
                                    f"samples, got {samples!r}")
        samples = [int(s) % count for s in samples]
    else:
        strain = history["displacement"] / height
        samples = [int(np.argmax(strain >= s)) for s in (0.01, 0.02, 0.05, 0.10, 0.15)
                   if strain[-1] >= s]
        if result.peak.found:
            samples.append(result.peak.index)
    mesh = _cohesive_mesh(result)
    density, area = result.scene.solid.density, float(result.scene.area)
    d0 = parent_size(mesh.points, mesh.triangles, measure)
    floor = _floor(result, mesh)
    lengths = mesh.cohesive_lengths
    p0 = perimeter(mesh.points, mesh.triangles, lengths)
    rows = []
    for sample in sorted({int(s) for s in samples}):
        pieces = result.fragments_at(sample)
        failed = result.state["failure_time"] <= history["time"][sample]
        rows.append(BreakageRow(
            sample=sample, strain=float(history["displacement"][sample] / height),
            specific_energy=float(specific_energy(history["external_work"][sample],
                                                  density, area)),
            t10=t_n(_sizes_of(result, pieces, measure), pieces.areas, d0, 10, floor),
            surface_ratio=1.0 + new_surface(lengths, failed) / p0,
            n_fragments=int(pieces.n_fragments)))
    return rows


def measures_of(result, measure: str = "area_equivalent") -> dict:
    """The breakage measures of a result at its end (and its peak): specific energies at
    the first major peak and at the end (J/kg), the specific fracture energy, the t_n
    family, the new surface, S, S/S0, the energy per new surface and the loading
    stiffness."""
    scene = _result(result).scene
    mesh = _cohesive_mesh(result)
    if measure not in SIZE_MEASURES:
        raise InvalidInputError(f"measure must be one of {SIZE_MEASURES}, got {measure!r}")
    density, area = scene.solid.density, float(scene.area)
    peak = result.peak
    lengths = mesh.cohesive_lengths
    p0 = perimeter(mesh.points, mesh.triangles, lengths)
    new = new_surface(lengths, result.failed)
    at_end = specific_energies(result.history, density, area)
    pieces = result.fragments
    d0 = parent_size(mesh.points, mesh.triangles, measure)
    floor = _floor(result, mesh)
    fracture = at_end["fracture"] * density * area
    row = {"measure": measure, "d0": d0, "mesh_floor": floor,
           **{f"{k}_end": v for k, v in at_end.items()},
           "new_surface": new, "specific_surface": specific_surface(p0, new, density, area),
           "surface_ratio": 1.0 + new / p0,
           "energy_per_new_surface": fracture / new if new > 0 else float("nan"),
           **t_family(_sizes_of(result, pieces, measure), pieces.areas, d0, floor)}
    if peak.found:
        at_peak = specific_energies(result.history, density, area, peak.index)
        row.update({f"{k}_peak": v for k, v in at_peak.items()})
        row["specific_fracture_energy"] = at_peak["platen_work"]
        row["loading_stiffness"] = loading_stiffness(result.displacement, result.force,
                                                     peak.index)
    else:
        row["specific_fracture_energy"] = row["loading_stiffness"] = float("nan")
    return row
