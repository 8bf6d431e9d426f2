"""Materials: the elastic solid, the cohesive traction-separation law, the rock of seed 003.

Examples
--------
>>> import fdem
>>> law = fdem.SANDSTONE.cohesive
>>> round(law.delta_nf / law.delta_n0, 6)  # 2 GIc kn / tn0^2
45.6
>>> fdem.CohesiveLaw(kn=1e12, ks=1e12, tn0=5e6, ts0=18e6, GIc=1.0, GIIc=165.0)
Traceback (most recent call last):
...
fdem.errors.InadmissibleLawError: mode I softening branch does not exist: ...
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .errors import InadmissibleLawError, InvalidInputError

__all__ = ["SANDSTONE", "SANDSTONE_MOHR_COULOMB", "CohesiveLaw", "Elastic", "Rock"]


def _positive(owner: str, **values: float) -> None:
    for name, value in values.items():
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise InvalidInputError(
                f"{owner}.{name} must be a positive finite number, got {value!r}")


@dataclass(frozen=True)
class Elastic:
    """Isotropic linear elastic solid in plane strain (SI: Pa, -, kg/m^3).

    Notes
    -----
    Plane-strain Lame constants ``lambda = E nu / ((1 + nu)(1 - 2 nu))`` and
    ``mu = E / (2 (1 + nu))``; P-wave speed ``sqrt((lambda + 2 mu) / rho)``; plane-strain
    bar speed ``sqrt(E / ((1 - nu^2) rho))``.
    """

    E: float
    nu: float
    density: float

    def __post_init__(self) -> None:
        _positive("Elastic", E=self.E, density=self.density)
        if not (isinstance(self.nu, int | float) and -1.0 < self.nu < 0.5):
            raise InvalidInputError(f"Elastic.nu must lie in (-1, 0.5), got {self.nu!r}")

    @property
    def lame_lambda(self) -> float:
        return self.E * self.nu / ((1.0 + self.nu) * (1.0 - 2.0 * self.nu))

    @property
    def shear_modulus(self) -> float:
        return self.E / (2.0 * (1.0 + self.nu))

    @property
    def plane_strain_modulus(self) -> float:
        """``E / (1 - nu^2)``."""
        return self.E / (1.0 - self.nu**2)

    @property
    def p_wave_speed(self) -> float:
        return math.sqrt((self.lame_lambda + 2.0 * self.shear_modulus) / self.density)

    @property
    def bar_wave_speed(self) -> float:
        """Speed of a long wave in a plane-strain strip with free sides."""
        return math.sqrt(self.plane_strain_modulus / self.density)


@dataclass(frozen=True)
class CohesiveLaw:
    """Bilinear mixed-mode cohesive law of seed 003 (eqs 2-11), SI units.

    Parameters
    ----------
    kn, ks : float
        Penalty stiffnesses per unit area (Pa/m); the constitutive thickness is 1 (eq 2),
        so traction = stiffness x separation.
    tn0, ts0 : float
        Onset tractions in pure mode I and II (Pa), the axes of the QUADS ellipse (eq 3).
    GIc, GIIc : float
        Fracture energies (J/m^2) that fix the pure-mode final separations (eqs 7-8).
    power : float
        Exponent of the power-law failure criterion (eq 11 has 2).
    mixed_mode : "seed003" or "effective"
        "seed003": damage ``D = sqrt(D_n^2 + D_s^2)`` from the per-mode eqs 4-6, as the
        paper writes it; with any mode mix at onset an element then fails long before the
        pure-mode final separation and dissipates a fraction of GIc (``docs/theory.md``,
        *The cohesive law and its readings*; the figures in
        ``docs/validation/measurements.md``). "effective": the effective-separation
        law of Abaqus COH2D4 (what seed 003 ran), which dissipates the power-law
        mixed-mode toughness of eq 11 on any proportional path. Pure modes agree.
    shear_friction : float
        Mohr-Coulomb coefficient ``mu_i = tan(phi)`` (>= 0) of the onset shear strength
        in compression: the QUADS criterion (eq 3) reads
        ``(<tn> / tn0)^2 + (ts / (ts0 + mu_i <-tn>))^2 >= 1`` with ``tn = kn dn``. 0 (the
        default, seed 003 as written) leaves the shear strength independent of the normal
        stress, so a compressed zone fails in shear at ts0 (the contact zones of a
        Brazilian disc do, at 0.58 tn0 of splitting stress). Only the onset changes: the
        softening runs from the raised onset separation to the same final separation
        ``2 GIIc / ts0``, and an element whose onset reaches it fails at onset, its
        stored energy dissipated.

    Raises
    ------
    InadmissibleLawError
        If a final separation ``2 G / t0`` is not beyond the onset separation ``t0 / k``:
        then the softening branch would have to go up, not down.
    """

    kn: float
    ks: float
    tn0: float
    ts0: float
    GIc: float
    GIIc: float
    power: float = 2.0
    mixed_mode: str = "seed003"
    shear_friction: float = 0.0

    def __post_init__(self) -> None:
        if self.mixed_mode not in ("seed003", "effective"):
            raise InvalidInputError(
                f"CohesiveLaw.mixed_mode must be 'seed003' or 'effective', got {self.mixed_mode!r}")
        if not (isinstance(self.shear_friction, int | float)
                and math.isfinite(self.shear_friction) and self.shear_friction >= 0):
            raise InvalidInputError(
                "CohesiveLaw.shear_friction is the Mohr-Coulomb coefficient tan(phi) of the "
                f"onset shear strength, a finite number >= 0; got {self.shear_friction!r}")
        _positive("CohesiveLaw", kn=self.kn, ks=self.ks, tn0=self.tn0, ts0=self.ts0,
                  GIc=self.GIc, GIIc=self.GIIc, power=self.power)
        for mode, k, t0, g, names in (
            ("I", self.kn, self.tn0, self.GIc, ("GIc", "tn0", "kn")),
            ("II", self.ks, self.ts0, self.GIIc, ("GIIc", "ts0", "ks")),
        ):
            onset, final = t0 / k, 2.0 * g / t0
            if not final > onset:
                raise InadmissibleLawError(
                    f"mode {mode} softening branch does not exist: final separation "
                    f"2 {names[0]} / {names[1]} = {final:.4g} m is not beyond the onset "
                    f"separation {names[1]} / {names[2]} = {onset:.4g} m; allowed is "
                    f"{names[0]} > {names[1]}^2 / (2 {names[2]}) = {t0 * t0 / (2 * k):.4g} J/m^2 "
                    f"(raise {names[0]} or {names[2]}, or lower {names[1]})"
                )

        if self.mixed_mode == "effective":
            self._check_mixed_modes()

    def _check_mixed_modes(self) -> None:
        """The effective law needs ``2 G_c > e`` (final beyond onset) at every mode mix."""
        phi = np.linspace(0.0, 0.5 * math.pi, 181)
        e_i = self.tn0**2 / self.kn * np.cos(phi) ** 2
        e_ii = self.ts0**2 / self.ks * np.sin(phi) ** 2
        energy = e_i + e_ii
        with np.errstate(divide="ignore"):
            toughness = ((e_i / energy / self.GIc) ** self.power
                         + (e_ii / energy / self.GIIc) ** self.power) ** (-1.0 / self.power)
        bad = 2.0 * toughness <= energy
        if np.any(bad):
            angle = math.degrees(phi[np.argmax(bad)])
            raise InadmissibleLawError(
                f"mixed-mode softening branch does not exist at onset angle {angle:.0f} deg "
                "on the QUADS ellipse: 2 G_c <= onset energy there; raise GIc and GIIc")

    @property
    def delta_n0(self) -> float:
        """Pure mode I onset separation ``tn0 / kn`` (m)."""
        return self.tn0 / self.kn

    @property
    def delta_s0(self) -> float:
        """Pure mode II onset separation ``ts0 / ks`` (m)."""
        return self.ts0 / self.ks

    @property
    def delta_nf(self) -> float:
        """Pure mode I final separation ``2 GIc / tn0`` (eq 7)."""
        return 2.0 * self.GIc / self.tn0

    @property
    def delta_sf(self) -> float:
        """Pure mode II final separation ``2 GIIc / ts0`` (eq 8)."""
        return 2.0 * self.GIIc / self.ts0

    def with_penalty(self, kn: float, ks: float | None = None) -> CohesiveLaw:
        """The same law with other penalty stiffnesses (``ks`` keeps the ratio ks/kn if None)."""
        ks = kn * self.ks / self.kn if ks is None else ks
        return replace(self, kn=float(kn), ks=float(ks))

    def mesh_objective(self, E: float, mesh_size: float, alpha: float = 50.0) -> CohesiveLaw:
        """Penalty chosen from the mesh: ``kn = alpha E / h``, ``ks`` in the law's ratio.

        In 1D the cohesive springs in series with elements of size h leave
        ``1 / (1 + E / (kn h)) = alpha / (1 + alpha)`` of the intact stiffness. What it
        keeps on the 50 mm disc and what it costs in time step: ``python -m studies
        penalty-report`` (``docs/validation/measurements.md``, *Penalty stiffness*).
        """
        _positive("mesh_objective", E=E, mesh_size=mesh_size, alpha=alpha)
        return self.with_penalty(alpha * E / mesh_size)


@dataclass(frozen=True)
class Rock:
    """The particle material: its solid, its cohesive law and the platens' steel.

    The platens are rigid in the solver; ``platen`` records the steel of Table 1.
    """

    solid: Elastic
    cohesive: CohesiveLaw
    platen: Elastic

    def __post_init__(self) -> None:
        for name, kind in (("solid", Elastic), ("cohesive", CohesiveLaw), ("platen", Elastic)):
            if not isinstance(getattr(self, name), kind):
                raise InvalidInputError(f"{name} must be an fdem.{kind.__name__}, got "
                                        f"{type(getattr(self, name)).__name__}")

    def with_cohesive(self, cohesive: CohesiveLaw) -> Rock:
        return replace(self, cohesive=cohesive)


#: Table 1 of seed 003 in SI, as read in DESIGN.md: steel platens, sandstone solid,
#: cohesive kn 9.5e12 Pa/m, ks 1.76e13 Pa/m, tn0 5 MPa, ts0 18 MPa, GIc 60 J/m^2,
#: GIIc 165 J/m^2.
SANDSTONE = Rock(
    solid=Elastic(E=15e9, nu=0.3, density=2500.0),
    cohesive=CohesiveLaw(kn=9.5e12, ks=1.76e13, tn0=5e6, ts0=18e6, GIc=60.0, GIIc=165.0),
    platen=Elastic(E=210e9, nu=0.3, density=7800.0),
)

#: :data:`SANDSTONE` with a Mohr-Coulomb onset shear strength ``ts0 + 0.6 <-tn>``
#: (``CohesiveLaw.shear_friction``; tan 31 degrees, a sandstone's internal friction angle,
#: not a value of seed 003). Its contact zones do not fail in shear under the Brazilian
#: jaws, so the disc splits from the centre at tn0 (docs/validation/measurements.md,
#: ``tests/test_crushing.py``).
SANDSTONE_MOHR_COULOMB = SANDSTONE.with_cohesive(replace(SANDSTONE.cohesive, shear_friction=0.6))
