"""Particle libraries by inverse Monte Carlo (seed 003, section 2.4).

For each particle, random phases are drawn and the contour of eq 21 is built from the
control amplitudes (F_2, F_3, F_16) of eqs 22-24; its indices are measured and it is
accepted when all three relative errors of eq 25,

    e = |SD - SD^t| / SD,

are at most the tolerance. Eqs 22-24 are regressions, not exact inverses of our
indices, so the loop corrects the controls from the measurements: the controls are
evaluated at *effective* targets T', updated after each rejected contour by the
fixed-point step T' <- T' + (T - SD) with the phases kept, up to ``corrections`` times
before new phases are drawn. The offset T' - T of accepted particles is averaged over
the library and starts the next particle, so later particles need fewer attempts.

Under the "lowpass" roughness reading (:data:`shapes.indices.ROUGHNESS_READINGS`) the
roughness is the RMS of the n >= 16 band, proportional to F_16, and eq 24 overshoots
about 39 times: the additive step on Rg' then contracts by only about 1 - 1/39 per
correction and the clip at Rg' = 0 stops it short. Under that reading the loop corrects
F_16 itself multiplicatively, F_16' <- F_16' Rg / SD_Rg, which converges in one or two
steps for a response proportional to F_16; the offset carried between particles is then
log(F_16' / F_16(Rg)) for that component.

Every contour measured counts as an attempt; the acceptance rate of a particle is
1 / attempts. Each particle is regenerated exactly from its stored controls and phase
seed by :meth:`ParticleLibrary.regenerate`.
"""

from __future__ import annotations

import hashlib
import logging
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import fourier, indices
from .archive import read_archive, write_archive
from .errors import DamagedFileError, InvalidInputError
from .fractal import fractal_dimension
from .indices import Indices, measure_valid
from .polygon import DIAMETER_RANGE
from .progress import reporter

log = logging.getLogger(__name__)

FORMAT = "fdem-particles.library"
FORMAT_VERSION = 1
#: Pixels across the largest dimension when rasterising for the fractal dimension.
FRACTAL_RESOLUTION = 512
FRACTAL_OFFSETS = 16
#: Largest library :func:`generate_library` makes (a library of 20 takes seconds).
MAX_PARTICLES = 100_000
#: Most contour points a particle may have.
MAX_POINTS = 1 << 20

_ARRAYS = {
    "contours": np.float64,
    "controls": np.float64,
    "measured": np.float64,
    "fractal_dimension": np.float64,
    "phase_seeds": np.uint64,
    "attempts": np.int64,
}


def _frozen_array(value, dtype) -> np.ndarray:
    # a read-only view: the caller's own array, if no copy was needed, stays writeable
    a = np.ascontiguousarray(value, dtype=dtype).view()
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class ParticleLibrary:
    """Particles generated for one target (EI, Rd, Rg), with their provenance.

    Attributes
    ----------
    targets : (3,) float64
        Target EI, Rd, Rg.
    contours : (n, n_points, 2) float64
        Counter-clockwise contours in metres, centroid at the origin, major axis on x.
    controls : (n, 3) float64
        The (F_2, F_3, F_16) each particle was built from.
    phase_seeds : (n,) uint64
        Seed of the phases of each particle (``numpy.random.default_rng``).
    measured : (n, 3) float64
        Measured EI, Rd, Rg of each particle.
    fractal_dimension : (n,) float64
        Box-counting dimension of the filled particle (eq 15).
    attempts : (n,) int64
        Contours measured until the particle was accepted.
    parameters : dict
        Generator parameters (seed, tolerance, area, n_points, n_harmonics, tail,
        corrections, definitions of the indices and of F_D) and version.
    """

    targets: np.ndarray
    contours: np.ndarray
    controls: np.ndarray
    phase_seeds: np.ndarray
    measured: np.ndarray
    fractal_dimension: np.ndarray
    attempts: np.ndarray
    parameters: dict = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "targets", _frozen_array(self.targets, np.float64))
        for name, dtype in _ARRAYS.items():
            object.__setattr__(self, name, _frozen_array(getattr(self, name), dtype))
        n = len(self.contours)
        if self.contours.ndim != 3 or self.contours.shape[2] != 2:
            raise InvalidInputError(f"contours must be (n, n_points, 2), got {self.contours.shape}")
        for name in ("controls", "measured"):
            if getattr(self, name).shape != (n, 3):
                raise InvalidInputError(f"{name} must be ({n}, 3), got {getattr(self, name).shape}")
        for name in ("phase_seeds", "fractal_dimension", "attempts"):
            if getattr(self, name).shape != (n,):
                raise InvalidInputError(f"{name} must be ({n},), got {getattr(self, name).shape}")

    def __len__(self) -> int:
        return len(self.contours)

    def __repr__(self) -> str:
        t, m = self.targets, self.measured
        measured = (f"measured EI={m[:, 0].mean():.3f} Rd={m[:, 1].mean():.3f} "
                    f"Rg={m[:, 2].mean():.4f} (means)" if len(self) else "empty")
        seed = self.parameters.get("seed")
        return (f"ParticleLibrary(n={len(self)}, targets EI={t[0]:g} Rd={t[1]:g} Rg={t[2]:g}, "
                f"{measured}, tolerance={self.parameters.get('tolerance')}, seed={seed})")

    @property
    def reading(self) -> str:
        """The roughness reading the particles were measured under (a library written
        before readings were named: "moving_average", the only one then)."""
        return self.parameters.get("indices", {}).get("rg_reading", "moving_average")

    @property
    def acceptance_rate(self) -> np.ndarray:
        """Per particle: 1 / attempts."""
        return 1.0 / self.attempts

    @property
    def overall_acceptance_rate(self) -> float:
        """Accepted particles over all contours measured."""
        return len(self) / float(self.attempts.sum())

    @property
    def relative_errors(self) -> np.ndarray:
        """(n, 3) relative errors of eq 25, |SD - SD^t| / SD."""
        return np.abs(self.measured - self.targets) / self.measured

    def indices(self, i: int) -> Indices:
        return Indices(*map(float, self.measured[i]))

    def regenerate(self, i: int) -> np.ndarray:
        """Rebuild contour ``i`` from its controls and phase seed (bitwise identical)."""
        if (isinstance(i, bool) or not isinstance(i, int | np.integer)
                or not -len(self) <= i < len(self)):
            raise InvalidInputError(f"i must be an integer index of the {len(self)} "
                                    f"particles, got {i!r}")
        p = self.parameters
        F = fourier.amplitudes_from_controls(*self.controls[i], p["n_harmonics"], p["tail"])
        return fourier.synthesize(F, int(self.phase_seeds[i]), p["n_points"], p["area"])

    def save(self, path) -> Path:
        """Write the library to one ``.npz`` file (no pickle).

        The archive holds the arrays of the attributes above under their names, and
        ``metadata``: UTF-8 JSON bytes (uint8) with ``format``, ``version``,
        ``targets`` and ``parameters``. Read it back with :func:`load_library`.
        """
        path = Path(path)
        meta = {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "targets": [float(t) for t in self.targets],
            "parameters": self.parameters,
        }
        arrays = {name: getattr(self, name) for name in _ARRAYS}
        write_archive(path, meta, arrays, sort_keys=True)
        return path


def load_library(path) -> ParticleLibrary:
    """Read a library written by :meth:`ParticleLibrary.save`.

    Every particle is rebuilt from its stored controls and phase seed
    (:meth:`ParticleLibrary.regenerate`) and compared with its stored contour, so a file
    whose arrays disagree with each other is refused even where its checksums hold.

    Raises
    ------
    DamagedFileError
        Naming the path and what is wrong: missing, empty, truncated, a corrupted entry
        (the zip CRC-32 of every array is checked), not a library (another kind of file),
        another format version, or contours that its controls do not give.
    """
    path = Path(path)
    meta, arrays = read_archive(path, "particle library", FORMAT, FORMAT_VERSION,
                                tuple(_ARRAYS))
    for name, dtype in _ARRAYS.items():
        if arrays[name].dtype != dtype:
            raise DamagedFileError(f"{path}: {name} has dtype {arrays[name].dtype}, "
                                   f"expected {dtype}")
    try:
        library = ParticleLibrary(targets=meta["targets"], parameters=meta["parameters"],
                                  **arrays)
    except (KeyError, TypeError, ValueError) as error:
        raise DamagedFileError(f"{path}: inconsistent library ({error})") from None
    p = library.parameters
    if all(key in p for key in ("n_harmonics", "tail", "n_points", "area")):
        for i in range(len(library)):
            try:
                rebuilt = library.regenerate(i)
            except (TypeError, ValueError) as error:
                raise DamagedFileError(f"{path}: particle {i} cannot be rebuilt from its "
                                       f"controls ({error})") from None
            scale = float(np.abs(rebuilt).max())
            if (rebuilt.shape != library.contours[i].shape
                    or not np.allclose(rebuilt, library.contours[i], rtol=0.0,
                                       atol=1e-9 * scale)):
                raise DamagedFileError(
                    f"{path}: the contour of particle {i} is not the one its controls and "
                    "phase seed give: the file was altered")
    return library


def seed_from_name(name: str) -> int:
    """A stable 63-bit seed derived from a name (SHA-256), for independent groups."""
    if not isinstance(name, str):
        raise InvalidInputError(f"name must be a string, got {type(name).__name__}")
    return int.from_bytes(hashlib.sha256(name.encode()).digest()[:8], "little") >> 1


def _relative_errors(measured: np.ndarray, targets: np.ndarray) -> np.ndarray:
    return np.abs(measured - targets) / measured


_LOWER = np.array([fourier.EI_RANGE[0], fourier.RD_RANGE[0], fourier.RG_RANGE[0]])
_UPPER = np.array([fourier.EI_RANGE[1], fourier.RD_RANGE[1], fourier.RG_RANGE[1]])


def generate_library(
    EI: float,
    Rd: float,
    Rg: float,
    n: int,
    tolerance: float = 0.05,
    seed: int = 0,
    area: float = fourier.DEFAULT_AREA,
    max_attempts: int = 400,
    n_points: int = 2048,
    tail: str = "printed",
    corrections: int = 6,
    fractal_resolution: int = FRACTAL_RESOLUTION,
    progress=None,
    reading: str = indices.ROUGHNESS_READING,
) -> ParticleLibrary:
    """Generate ``n`` particles whose indices are within ``tolerance`` of the targets.

    Parameters
    ----------
    EI, Rd, Rg : float
        Targets, inside the domains of eqs 22-24 (see :mod:`shapes.fourier`).
    n : int
        Number of particles, >= 1.
    tolerance : float
        Threshold of the relative errors of eq 25, in (0, 1).
    seed : int
        Library seed, >= 0; particle k draws from ``SeedSequence(seed, spawn_key=(k,))``.
    area : float
        Area of every particle, m^2.
    max_attempts : int
        Contours measured per particle before giving up with a ``ValueError`` that
        reports the best relative errors reached.
    corrections : int
        Fixed-phase corrections of the controls before new phases are drawn.
    progress : bool or callable, optional
        True: a bar with the time left on stderr (when it is a terminal); a callable is
        called as ``progress(done)`` with the particles accepted so far (of ``n``).
    reading : str
        The outline r' of the roughness, eq 14 (:data:`shapes.indices.ROUGHNESS_READINGS`),
        under which the particles are measured and accepted; stored in the parameters.

    Returns
    -------
    ParticleLibrary
    """
    fourier.control_amplitudes(EI, Rd, Rg)  # domain check with the regressions' message
    reading = indices.check_reading(reading)
    targets = np.array([EI, Rd, Rg], dtype=np.float64)
    if targets[2] <= 0.0 or targets[1] <= 0.0:
        raise InvalidInputError(
            "Rd and Rg targets must be > 0: eq 25 divides by the measured index")
    if not (isinstance(n, (int, np.integer)) and n >= 1):
        raise InvalidInputError(
            f"n = {n!r}: the library needs an integer number of particles n >= 1")
    n = int(n)
    tolerance = float(tolerance)
    if not (0.0 < tolerance < 1.0):
        raise InvalidInputError(f"tolerance = {tolerance}: allowed 0 < tolerance < 1")
    if not (isinstance(seed, (int, np.integer)) and seed >= 0):
        raise InvalidInputError(f"seed = {seed!r}: must be an integer >= 0")
    if n > MAX_PARTICLES:
        raise InvalidInputError(f"n = {n}: at most {MAX_PARTICLES:,} particles per library "
                                "(shapes.library.MAX_PARTICLES); make several libraries")
    for name, value in (("max_attempts", max_attempts), ("corrections", corrections)):
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
            raise InvalidInputError(f"{name} = {value!r}: must be an integer >= 1")
    area = float(area)
    if not (math.isfinite(area) and area > 0.0):
        raise InvalidInputError(f"area = {area!r}: must be finite and > 0")
    diameter, (low, high) = math.sqrt(4.0 * area / math.pi), DIAMETER_RANGE
    if not low <= diameter <= high:
        hint = ("if it is in square millimetres, divide it by 1e6 (lengths are in metres)"
                if diameter > high else "lengths are in metres")
        warnings.warn(f"area = {area:g} m^2 makes particles {diameter:.3g} m across, outside "
                      f"{low:g}-{high:g} m (shapes.polygon.DIAMETER_RANGE): {hint}",
                      UserWarning, stacklevel=2)
    n_harmonics = fourier.N_HARMONICS
    fourier.amplitudes_from_controls(0.0, 0.0, 0.0, n_harmonics, tail)  # validates tail
    if not (isinstance(n_points, (int, np.integer))
            and 8 * n_harmonics <= n_points <= MAX_POINTS):
        raise InvalidInputError(
            f"n_points = {n_points!r}: need an integer from {8 * n_harmonics} (8 per "
            f"wavelength of harmonic {n_harmonics}) to {MAX_POINTS:,}"
        )
    update, close = reporter(progress, n, "library", "particle")

    offset = np.zeros(3)
    rows = []
    try:
        for k in range(n):
            rng = np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(k,)))
            row, used = _one_particle(
                targets, offset, rng, tolerance, int(max_attempts), int(corrections),
                n_points, area, n_harmonics, tail, k, reading,
            )
            # running mean of the effective-target offsets that worked so far
            offset += (used - offset) / (k + 1)
            rows.append(row)
            if update is not None:
                update(k + 1)
    finally:
        close()

    contours = np.stack([r[0] for r in rows])
    fd = np.array([
        fractal_dimension(c, resolution=fractal_resolution, offsets=FRACTAL_OFFSETS, seed=0)
        for c in contours
    ])
    parameters = {
        "seed": int(seed),
        "tolerance": tolerance,
        "area": area,
        "n_points": int(n_points),
        "n_harmonics": n_harmonics,
        "tail": tail,
        "corrections": int(corrections),
        "max_attempts": int(max_attempts),
        "relative_error": "|SD - SD_target| / SD (eq 25)",
        "indices": {
            "EI": "minimum / maximum Feret diameter",
            "n_samples": indices.N_SAMPLES,
            "rg_window": indices.RG_WINDOW,
            "rd_harmonics": indices.RD_HARMONICS,
            "rg_reading": reading,
        },
        "fractal": {"resolution": int(fractal_resolution), "offsets": FRACTAL_OFFSETS, "seed": 0},
        "package_version": _package_version(),
    }
    return ParticleLibrary(
        targets=targets,
        contours=contours,
        controls=np.array([r[1] for r in rows]),
        phase_seeds=np.array([r[2] for r in rows], dtype=np.uint64),
        measured=np.array([r[3] for r in rows]),
        fractal_dimension=fd,
        attempts=np.array([r[4] for r in rows], dtype=np.int64),
        parameters=parameters,
    )


#: Bounds of the corrected F_16 under the "lowpass" reading: above zero (a multiplicative
#: step never reaches it) and at most eq 24's F_16 at the top of its domain.
_F16_BOUNDS = (1e-9, fourier.control_amplitudes(1.0, 0.0, fourier.RG_RANGE[1])[2])


def _start(targets, offset, reading):
    """The corrected state a particle starts from: effective (EI', Rd', Rg'), or
    (EI', Rd', F_16') under the "lowpass" reading."""
    effective = np.clip(targets + offset, _LOWER, _UPPER)
    if reading == "lowpass":
        f16 = fourier.control_amplitudes(*targets)[2]
        effective[2] = np.clip(f16 * math.exp(offset[2]), *_F16_BOUNDS)
    return effective


def _controls(state, reading):
    if reading == "lowpass":
        f2, f3, _ = fourier.control_amplitudes(state[0], state[1], 0.0)
        return f2, f3, float(state[2])
    return fourier.control_amplitudes(*state)


def _corrected(state, targets, measured, reading):
    """One fixed-point correction (module docstring)."""
    out = np.clip(state + (targets - measured), _LOWER, _UPPER)
    if reading == "lowpass":
        out[2] = np.clip(state[2] * targets[2] / measured[2], *_F16_BOUNDS)
    return out


def _offset(state, targets, reading):
    """The offset that :func:`_start` turns back into ``state``."""
    offset = state - targets
    if reading == "lowpass":
        offset[2] = math.log(state[2] / fourier.control_amplitudes(*targets)[2])
    return offset


def _one_particle(targets, offset, rng, tolerance, max_attempts, corrections,
                  n_points, area, n_harmonics, tail, k, reading):
    attempts = 0
    best = np.full(3, np.inf)
    while attempts < max_attempts:
        phase_seed = int(rng.integers(0, 2**63, dtype=np.int64))
        phases = fourier.random_phases(phase_seed, n_harmonics)
        effective = _start(targets, offset, reading)
        for _ in range(corrections):
            if attempts >= max_attempts:
                break
            controls = _controls(effective, reading)
            F = fourier.amplitudes_from_controls(*controls, n_harmonics, tail)
            try:
                contour = fourier._polar_contour(F, phases, n_points, area)
            except ValueError:
                break  # not star-shaped with these phases: draw new ones
            attempts += 1
            try:
                measured = measure_valid(contour, reading).as_array()
            except ValueError:
                # star-shaped about the polar origin but not about the centroid, where
                # eqs 13-14 are measured: rare (none in 1800 contours at the regression
                # amplitudes), so draw new phases rather than bend the definition
                break
            err = _relative_errors(measured, targets)
            if err.max() < best.max():
                best = err
            if np.all(err <= tolerance):
                log.debug("particle %d accepted after %d attempts", k, attempts)
                return ((contour, controls, phase_seed, measured, attempts),
                        _offset(effective, targets, reading))
            effective = _corrected(effective, targets, measured, reading)
    raise InvalidInputError(
        f"particle {k}: no contour within tolerance {tolerance} after {max_attempts} attempts "
        f"for targets EI={targets[0]}, Rd={targets[1]}, Rg={targets[2]}; best relative errors "
        f"reached: EI {best[0]:.3g}, Rd {best[1]:.3g}, Rg {best[2]:.3g}. Raise max_attempts "
        "or tolerance, or move the targets."
    )


def _package_version() -> str:
    try:
        from importlib.metadata import version

        return version("fdem-particles")
    except Exception:  # not installed (running from a source tree)
        return "unknown"
