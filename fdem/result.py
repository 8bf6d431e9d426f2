"""What a run returns, and its file format (.npz arrays plus JSON metadata, no pickle).

File format ``fdem-particles.result`` version 2 (version 1 had no fragment contact): a
NumPy ``.npz`` archive (read with ``allow_pickle=False``) holding

- ``history/<name>``: one float64 array per history column (:data:`HISTORY_COLUMNS`);
- ``damage``, ``failed``: per cohesive element (float64, bool);
- ``mesh/points``, ``mesh/triangles``: the intact mesh the scene was built from
  (the cohesive mesh is rebuilt from it by :func:`fdem.insert_cohesive`, deterministic);
- ``scene/fixed`` if the scene fixed degrees of freedom; ``state/final_positions``
  (always: the broken particle's fractal dimension needs them); ``state/positions``,
  ``state/velocities`` if the scene asked for ``final_state``;
- ``metadata``: UTF-8 JSON (uint8) with ``format``, ``version``, the scalars of the
  result and :meth:`Scene.describe`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from shapes.archive import read_archive, write_archive

from .cohesive import CohesiveMesh, insert_cohesive
from .errors import DamagedFileError, InvalidInputError
from .kernels.columns import ENERGY_COLUMNS
from .loading import peak_search_start
from .mesh import TriMesh
from .post.measures import (
    Crack,
    Fragments,
    Peak,
    first_major_peak,
    projection_dimension,
    scene_fragments,
    separating_crack,
)

__all__ = ["FORMAT", "HISTORY_COLUMNS", "LIMITING_TERMS", "Result", "load_result"]

FORMAT = "fdem-particles.result"
VERSION = 3
#: Versions :func:`load_result` reads: 2 (the scene's options flat, before the items) is
#: upgraded on reading (:func:`_scene_v2`).
READ_VERSIONS = (2, 3)

#: Columns of the energy account that only the run's guards use.
INTERNAL_COLUMNS = ("kinetic_shadow", "min_jacobian")

#: History columns, per unit thickness (N/m, J/m) and SI otherwise. ``force_top`` and
#: ``force_bottom`` are the mean platen forces over the interval that ends at the sample
#: (impulse over time, by the trapezoid of the external work, so that the top force times
#: the speed and the interval is the interval's work): a load cell's reading. A sample of
#: the force at one step aliases the chatter of a stiff contact (the platen penalty x 1000
#: case of ``python -m studies stability`` read 258 kN/m at the bottom beside 81-87).
HISTORY_COLUMNS = ("time", "displacement", "platen_speed", "speed_change_work", "force_top",
                   "force_bottom", "external_work",
                   *(name for name in ENERGY_COLUMNS if name not in INTERNAL_COLUMNS),
                   "fragment_penetration", "fragment_created", "energy_error", "steps", "dt",
                   "dt_limit",
                   "dt_limiting", "n_fragments", "n_pieces", "largest_fragment",
                   "median_fragment_diameter", "n_ejected", "ejected")

#: The terms that may limit the time step, in the order of the history's ``dt_limiting``
#: codes (:mod:`fdem.timestep`): the row sums' dominant term, or the platen resolution.
LIMITING_TERMS = ("solid", "cohesive", "contact", "fragment", "platen resolution")

_SCALARS = ("dt", "dt_limit", "dt_limiting", "steps", "wall_time", "energy_balance_error",
            "stop_reason", "stiffness_ratio", "max_penetration")


@dataclass(frozen=True, eq=False)
class Result:
    """History and final state of a run.

    Attributes
    ----------
    history : dict of str to (n,) arrays
        Samples taken between chunks of steps (:data:`HISTORY_COLUMNS`): time, platen
        displacement (gap decrease), platen speed and the work of its changes
        (:mod:`fdem.loading`, part of the external work), compressive forces of the top
        and bottom platens, external work of the platens, kinetic and strain energy,
        cohesive elastic energy, fracture dissipation by mode, damping work, contact energy
        (normal and tangential springs), friction dissipation at the platens and between
        fragments (``fragment_friction``), the kinetic energy of the pieces that left the
        platens (``ejected``, and their number ``n_ejected``), relative energy balance
        error, failed elements, largest damage, deepest platen penetration; the step count
        (``steps``), the time step, its stable limit and the limiting term (``dt``,
        ``dt_limit``, ``dt_limiting``: an index into :data:`LIMITING_TERMS`), which fall
        when failures free faces whose nodes may touch a platen; and the fragments
        (``n_fragments`` of at least 0.1 % of the area, ``n_pieces``, the largest one's
        area fraction ``largest_fragment`` and the fragments' median area-equivalent
        diameter ``median_fragment_diameter``, m). :meth:`fragments_at` gives every piece
        at any sample.
    energy_balance_error : float
        Largest relative energy balance error over the history,
        ``|W_ext - (K' - K_0 + U + U_coh + G_I + G_II + W_damp + U_c + W_fric + U_f + W_ff
        + K_ej)| / max(W_ext, sum of the terms' magnitudes, E_floor)`` (``U_f`` the
        fragment-contact energy, ``W_ff`` the friction between fragments, ``K_ej`` the
        ejected; the contact energy a rebuilt candidate list took in counts as error) with
        ``E_floor`` the strain energy of the particle at a uniform strain of 1e-6 (so that
        round-off at the start is not divided by zero). ``K'`` is the leapfrog kinetic energy
        ``m v_{n-1/2} . v_{n+1/2} / 2``, which the central-difference scheme conserves
        exactly for a linear system; the history's ``kinetic`` is ``m v_n^2 / 2``. ``K_0``
        is the (leapfrog) kinetic energy of the start (by default the particle starts in
        the platens' affine velocity field, see :class:`Scene`).
    dt, dt_limit : float
        Time step the run started with and the stable limit estimated for the scene (s);
        the history holds them at every sample.
    dt_limiting : str
        The term (solid, cohesive, contact, fragment) that dominates the critical row, or
        "platen resolution" when the step was cut below ``safety x dt_limit`` to keep
        every platen spring at ``omega_c dt <= 0.6`` (:mod:`fdem.timestep`).
    steps : int
    wall_time : float
        Seconds spent in the run: not in building the scene, nor in numba compiling
        kernels (``compile_time``); loading kernels from numba's cache counts here.
    stop_reason : str
        "displacement", "first_failure", "post_peak" or "max_steps".
    damage, failed : (k,) arrays
        Final damage and failure flag of each cohesive element.
    stiffness_ratio : float
        Static stiffness the cohesive penalty leaves the particle (``Scene.stiffness_ratio``).
    scene : Scene
    compile_time : float
        Seconds numba spent compiling kernels during the run (0 when every kernel came
        from its cache; nan in files that did not record it).
    timings : dict
        ``wall_time`` by part: ``steps`` (the numba step driver: forces, contact forces,
        update), ``contact_search`` (the fragment-contact candidate lists) and ``other``
        (history samples, guards, stop checks), in seconds; what a benchmark reads
        instead of timing the solver's internals. Empty for a loaded result.
    """

    history: dict
    energy_balance_error: float
    dt: float
    dt_limit: float
    dt_limiting: str
    steps: int
    wall_time: float
    stop_reason: str
    damage: np.ndarray
    failed: np.ndarray
    stiffness_ratio: float
    max_penetration: float
    scene: object
    state: dict = field(default_factory=dict)
    compile_time: float = math.nan
    timings: dict = field(default_factory=dict)

    def __repr__(self) -> str:
        if self.peak.found:
            peak = (f"peak_force={self.peak_force:.4g} N/m, crushing_strength="
                    f"{self.crushing_strength / 1e6:.4g} MPa, ")
        else:
            peak = "no first major peak, "
        return (f"Result({peak}n_fragments={self.n_fragments}, "
                f"stop_reason={self.stop_reason!r}, steps={self.steps}, "
                f"energy_balance_error={self.energy_balance_error:.2g}, "
                f"wall_time={self.wall_time:.3g} s)")

    @property
    def force(self) -> np.ndarray:
        """Mean of the top and bottom platen forces (N/m), each the mean over the interval
        that ends at the sample: the top one alone carries the platen's dynamic
        overshoot."""
        return 0.5 * (self.history["force_top"] + self.history["force_bottom"])

    @property
    def displacement(self) -> np.ndarray:
        return self.history["displacement"]

    # --- crushing measures (definitions in fdem.post.measures) ------------------------------------
    @cached_property
    def peak(self) -> Peak:
        """First major peak of the mean platen force (:func:`fdem.post.measures.first_major_peak`);
        with adaptive loading searched from the settled slow phase on
        (:func:`fdem.loading.peak_search_start`)."""
        start = peak_search_start(self.history["time"], self.history["platen_speed"],
                                  self.scene) if self.scene.loading.adaptive is not None else 0
        if start is None:  # never settled at the slow speed: no peak was searched for
            return first_major_peak(self.force)._replace(found=False)
        return first_major_peak(self.force, start=start)

    @property
    def peak_force(self) -> float:
        """``F'``: the first major peak of the mean platen force (N/m); nan if none yet.

        One run's peak carries the scatter of its mesh, which no slower speed removes:
        which face fails first decides the peak. Its spread over perturbed meshes and the
        default speed's error are measured in ``docs/validation/accuracy/defaults/``: read
        a speed or setting error below the mesh spread as below what one run can tell, and
        compare settings over several meshes or particles.
        """
        return self.peak.force if self.peak.found else float("nan")

    @property
    def peak_is_fracture(self) -> bool:
        """True if some cohesive element had failed by the drop that marks the peak.

        False for a peak found without any failure: between frictionless platens an
        irregular particle can tip over, and its force falls without a crack.
        """
        if not self.peak.found:
            return False
        end = min(self.peak.drop_index, len(self.history["n_failed"]) - 1)
        return bool(self.history["n_failed"][end] > 0)

    @property
    def peak_forces_top_bottom(self) -> tuple[float, float]:
        """Largest top and bottom platen forces up to the drop that marks the peak (N/m)."""
        end = self.peak.drop_index
        return (float(self.history["force_top"][:end].max()),
                float(self.history["force_bottom"][:end].max()))

    @property
    def peak_imbalance(self) -> float:
        """``|F_top - F_bottom| / (F_top + F_bottom)`` at the peak sample; nan without a
        peak. Quasi-statically both platens carry the load; a large imbalance means the
        peak is dynamic (a fast platen) or a contact spike (a platen penalty too stiff for
        the run), not the particle's strength."""
        if not self.peak.found:
            return float("nan")
        top = self.history["force_top"][self.peak.index]
        bottom = self.history["force_bottom"][self.peak.index]
        return float(abs(top - bottom) / (top + bottom)) if top + bottom > 0 else float("nan")

    @property
    def displacement_at_peak(self) -> float:
        return float(self.history["displacement"][self.peak.index]) if self.peak.found \
            else float("nan")

    @property
    def strain_at_peak(self) -> float:
        """Platen displacement at the peak over the initial particle height."""
        return self.displacement_at_peak / self.scene.height

    @property
    def crushing_strength(self) -> float:
        """``0.9 F' / d`` (Pa), d the area-equivalent diameter (2D reading of eq 26)."""
        return 0.9 * self.peak_force / self.scene.diameter

    @property
    def brazilian_strength(self) -> float:
        """``2 F' / (pi d)`` (Pa)."""
        return 2.0 * self.peak_force / (np.pi * self.scene.diameter)

    @property
    def contact_half_angle(self) -> float:
        """Half-angle ``alpha = asin(b / R)`` (rad) of the platen contacts at the peak, from
        the mean half-width ``b`` of the top and bottom contact nodes, ``R = d / 2``; nan
        if no peak."""
        if not self.peak.found:
            return float("nan")
        i = self.peak.index
        half = 0.5 * (self.history["contact_half_width_top"][i]
                      + self.history["contact_half_width_bottom"][i])
        return float(np.arcsin(min(1.0, 2.0 * half / self.scene.diameter)))

    @property
    def splitting_strength(self) -> float:
        """Brazilian strength corrected for the contact arc (Pa): Hondros's tensile stress
        at the centre of a disc loaded over the arcs ``2 alpha``,
        ``2 F' / (pi d) (sin 2 alpha - alpha) / alpha`` (:attr:`contact_half_angle`; the
        plain formula for a point load as alpha -> 0)."""
        alpha = self.contact_half_angle
        if not alpha > 0:
            return self.brazilian_strength
        return self.brazilian_strength * (np.sin(2.0 * alpha) - alpha) / alpha

    @property
    def elastic_energy_at_peak(self) -> float:
        """Strain plus cohesive elastic energy at the peak sample (J/m); nan if no peak."""
        if not self.peak.found:
            return float("nan")
        i = self.peak.index
        return float(self.history["strain"][i] + self.history["cohesive_elastic"][i])

    @cached_property
    def fragments(self) -> Fragments:
        """Fragments at the end of the run (:func:`fdem.post.measures.fragments`)."""
        return scene_fragments(self.scene, self.failed)

    def fragments_at(self, sample: int) -> Fragments:
        """Fragments at history sample ``sample``: the pieces over the elements that had
        not failed by its time (``state["failure_time"]``, recorded at the step of each
        failure with fragment contact, at the sample after it without)."""
        if "failure_time" not in self.state:
            raise InvalidInputError("this result has no failure times (a file written "
                                    "before they were recorded): only its final fragments "
                                    "are known")
        count = len(self.history["time"])
        if (isinstance(sample, bool) or not isinstance(sample, int | np.integer)
                or not -count <= sample < count):
            raise InvalidInputError(f"sample must be an integer index of the {count} history "
                                    f"samples, got {sample!r}")
        time = self.history["time"][sample]
        return scene_fragments(self.scene, self.state["failure_time"] <= time)

    @property
    def separating_crack(self) -> Crack:
        """The crack between the two largest fragments at the end of the run
        (:func:`fdem.post.measures.separating_crack`)."""
        if not isinstance(self.scene.mesh, CohesiveMesh):
            return Crack(False, float("nan"), float("nan"), 0.0, 0)
        return separating_crack(self.scene.mesh, self.failed, self.fragments.labels)

    def parting_crack(self, fraction: float = 0.1) -> Crack:
        """The crack that parted the particle: between its two largest fragments at the
        first history sample at which both hold at least ``fraction`` of its area
        (:func:`fdem.post.measures.separating_crack` over the elements failed by then, from
        ``state["failure_time"]``). Past that moment the pieces go on breaking, and at the
        end of a long run the two largest need not be the two halves (not found if the
        particle never parted so)."""
        if not 0.0 < fraction <= 0.5:
            raise InvalidInputError(f"fraction must lie in (0, 0.5], got {fraction!r}")
        missing = Crack(False, float("nan"), float("nan"), 0.0, 0)
        if not isinstance(self.scene.mesh, CohesiveMesh):
            return missing
        n_pieces = self.history["n_pieces"]
        # the pieces change only where a failure split one
        changes = np.flatnonzero(np.diff(n_pieces, prepend=1.0) != 0)
        for sample in changes:
            pieces = self.fragments_at(int(sample))
            if len(pieces.mass_fractions) > 1 and pieces.mass_fractions[1] >= fraction:
                failed = self.state["failure_time"] <= self.history["time"][sample]
                return separating_crack(self.scene.mesh, failed, pieces.labels)
        return missing

    @cached_property
    def fractal_dimension_intact(self) -> float:
        """Box-counting dimension of the undeformed mesh's projection (512 px)."""
        return projection_dimension(self.scene.points, self.scene.triangles)

    @cached_property
    def fractal_dimension_broken(self) -> float:
        """Box-counting dimension of the deformed triangles' projection at the end of the
        run (512 px; the platen strain of ``history["displacement"][-1] / height``)."""
        return projection_dimension(self.state["final_positions"], self.scene.triangles)

    @property
    def n_fragments(self) -> int:
        """Fragments of at least 0.1 % of the particle's area at the end of the run."""
        return self.fragments.n_fragments

    def write_snapshots(self, path) -> Path:
        """Write the snapshots as an XDMF time series for ParaView
        (:func:`fdem.post.snapshots.write_snapshots`)."""
        from .post.snapshots import write_snapshots

        return write_snapshots(self, path)

    def save(self, path) -> Path:
        """Write the result to ``path`` (``.npz`` appended if missing)."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_suffix(path.suffix + ".npz")
        mesh = self.scene.mesh
        intact = mesh.merged() if isinstance(mesh, CohesiveMesh) else mesh
        arrays = {f"history/{k}": np.asarray(v, dtype=np.float64) for k, v in self.history.items()}
        arrays.update({
            "damage": self.damage, "failed": self.failed,
            "mesh/points": intact.points, "mesh/triangles": intact.triangles,
        })
        if self.scene.fixed is not None:
            arrays["scene/fixed"] = self.scene.fixed
        for name, value in self.state.items():
            arrays[f"state/{name}"] = value
        metadata = {"format": FORMAT, "version": VERSION, "scene": self.scene.describe()}
        metadata.update({name: _json_scalar(getattr(self, name)) for name in _SCALARS})
        metadata["compile_time"] = float(self.compile_time)
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            write_archive(path, metadata, arrays, compressed=True)
        except OSError as error:
            raise InvalidInputError(f"cannot write the result to {path}: "
                                    f"{error.strerror or error}") from None
        return path


def _json_scalar(value):
    return value.item() if isinstance(value, np.generic) else value


def _scene_v2(flat: dict) -> dict:
    """A version 2 scene description (every option a flat key) in version 3's form (a
    table per item, :data:`fdem.scene.RENAMED`), with the values that files written
    before an option existed ran with."""
    from .scene import BEFORE_OPTIONS, RENAMED

    old = {**BEFORE_OPTIONS,
           "corner_window": flat.get("handover_window", BEFORE_OPTIONS["handover_window"])}
    scene = {key: flat[key] for key in ("solid", "law", "cohesive", "info")}
    scene["elastic_zone"] = flat.get("elastic_zone", 0.0)
    scene["stop"] = flat["stop"]
    for name, (item, field_name) in RENAMED.items():
        value = flat[name] if name in flat else old[name] if name in old else None
        if name == "loading" and name not in flat:
            continue
        scene.setdefault(item, {})[field_name] = value
    return scene


def load_result(path) -> Result:
    """Read a result written by :meth:`Result.save`, rebuilding its scene (no remeshing).

    Raises
    ------
    DamagedFileError
        Naming the path and what is wrong: missing, empty, truncated, a corrupted entry
        (the zip CRC-32 of every array is checked), another kind of file, another format
        version, or arrays that disagree with the mesh or with each other.
    """
    from shapes.errors import DamagedFileError as _Damaged

    from .scene import Scene

    path = Path(path)
    try:
        metadata, arrays = read_archive(path, "result", FORMAT, READ_VERSIONS,
                                        ("damage", "failed", "mesh/points", "mesh/triangles"))
    except _Damaged as error:
        raise DamagedFileError(str(error)) from None
    try:
        history = {name.split("/", 1)[1]: arrays[name] for name in arrays
                   if name.startswith("history/")}
        p = metadata["scene"]
        if metadata["version"] == 2:
            p = _scene_v2(p)
        intact = TriMesh(arrays["mesh/points"], arrays["mesh/triangles"])
        mesh = insert_cohesive(intact) if p["cohesive"] else intact
        scene = Scene.from_description(p, mesh, fixed=arrays.get("scene/fixed"))
        state = {name.split("/", 1)[1]: arrays[name] for name in arrays
                 if name.startswith("state/")}
        scalars = {name: metadata[name] for name in _SCALARS}
    except KeyError as error:
        raise DamagedFileError(f"{path} lacks the entry {error}") from None
    except (TypeError, ValueError, AttributeError, InvalidInputError) as error:
        # a metadata value of the wrong type or out of its domain: the file was altered
        raise DamagedFileError(f"{path}: its metadata does not describe a valid scene "
                               f"({type(error).__name__}: {error})") from None
    lengths = {name: len(values) for name, values in history.items()}
    if not history or len(set(lengths.values())) != 1:
        raise DamagedFileError(f"{path}: the history columns have different lengths "
                               f"({dict(sorted(lengths.items())[:4])} ...)")
    n_cohesive = mesh.n_cohesive if isinstance(mesh, CohesiveMesh) else 0
    for name in ("damage", "failed"):
        if arrays[name].shape != (n_cohesive,):
            raise DamagedFileError(f"{path}: {name} holds {arrays[name].shape} values for a "
                                   f"mesh of {n_cohesive} cohesive elements")
    return Result(history=history, damage=arrays["damage"], failed=arrays["failed"],
                  scene=scene, state=state,
                  compile_time=float(metadata.get("compile_time", math.nan)), **scalars)
