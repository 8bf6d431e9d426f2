"""The cohesive law of seed 003 at one point (numba kernels): the QUADS onset measure,
the damage of a mode and the effective-separation law's onset, with the arrays the
element kernels read (:mod:`fdem.kernels.cohesive`).

Notes
-----
- Onset by QUADS (eq 3): ``(<kn dn> / tn0)^2 + (ks ds / ts)^2 >= 1``, the shear strength
  ``ts = ts0 + mu_i kn <-dn>`` (``mu_i`` the law's ``shear_friction``, 0 in seed 003).
- Damage of a mode (eqs 5-8): ``D_x = dxf (dx_max - dx0) / (dx_max (dxf - dx0))`` for
  ``dx_max > dx0`` (0 otherwise, 1 beyond ``dxf``), ``dnf = 2 GIc / tn0``,
  ``dsf = 2 GIIc / ts0``; a mode whose onset component is below :data:`ABSENT` of its
  pure-mode onset separation is absent and keeps ``D_x = 0``.
- The effective-separation law (Camanho and Davila 2002, Abaqus COH2D4):
  ``dm = sqrt(<dn>^2 + ds^2)``, ``dmf`` from the power-law criterion with the mode mix of
  the onset (:func:`effective_onset`).

The law and its readings in full: ``docs/theory.md``, *The cohesive law and its readings*.
"""

from __future__ import annotations

import math

import numpy as np

from ..config import kernel
from .columns import CORNER0, CORNER1, FADE0, FADE1, N_STATE

__all__ = ["ABSENT", "effective_onset", "handover_windows", "initial_state", "law_array",
           "mode_damage", "quads"]

# Onset component, relative to the pure-mode onset separation, below which a mode counts
# as absent from the onset (pure-mode loading up to round-off).
ABSENT = 1e-9


def law_array(law, handover: tuple[float, ...] = (math.inf, math.inf),
              friction: float = 0.0) -> np.ndarray:
    """The law's constants in the order the kernels read them, the handover windows
    ``(s0, s1)`` over which a failed pair's compression penalty hands over to fragment
    contact (infinite without fragment contact: the penalty stays) and ``(c0, c1)`` of
    the contact between triangles that share one corner only (``(s0, s1)`` if not given),
    and the Coulomb coefficient between fragments. ``MU_KN_TS0`` is
    ``shear_friction kn / ts0``: the shear strength over ts0 is ``1 + MU_KN_TS0 <-dn>``."""
    window = tuple(handover) if len(handover) == 4 else (*handover, *handover)
    return np.array([law.kn, law.ks, law.tn0, law.ts0, law.delta_nf, law.delta_sf,
                     law.GIc, law.GIIc, law.power, float(law.mixed_mode == "effective"),
                     law.kn / law.tn0, law.ks / law.ts0, window[0], window[1], friction,
                     window[2], window[3], law.shear_friction * law.kn / law.ts0],
                    dtype=np.float64)


def initial_state(n: int) -> np.ndarray:
    """Undamaged state of ``n`` elements."""
    return np.zeros((n, N_STATE), dtype=np.float64)


@kernel
def quads(dn, ds, kn_tn0, ks_ts0, mu_kn_ts0):
    """QUADS measure of eq 3 at the separation ``(dn, ds)``,
    ``(kn <dn> / tn0)^2 + (ks ds / (ts0 (1 + MU_KN_TS0 <-dn>)))^2`` (the Mohr-Coulomb
    shear strength of ``shear_friction``; with 0 it is the measure of seed 003 to the
    bit). The law's columns come as scalars so that the block pass can keep them out of
    its loop."""
    # squared with ** as before the friction term existed: shear * shear would let the
    # compiler fuse it into the sum (fma) and change the measure's last bit
    shear = ks_ts0 * abs(ds) / (1.0 + mu_kn_ts0 * max(-dn, 0.0))
    return (kn_tn0 * max(dn, 0.0)) ** 2 + shear ** 2


@kernel
def mode_damage(d_max, d0, df):
    """Linear-softening damage of one mode, eqs 5-6; 0 for a mode absent at onset."""
    if d0 <= 0.0 or d_max <= d0:
        return 0.0
    if d_max >= df:
        return 1.0
    return df * (d_max - d0) / (d_max * (df - d0))


@kernel
def effective_onset(dn0, ds0, kn, ks, g_ic, g_iic, p):
    """Effective onset and final separations of the power-law mixed-mode law.

    ``dm0 = |(dn0, ds0)|``; with the onset energy fractions ``m_I = kn dn0^2 / e``,
    ``m_II = ks ds0^2 / e`` (``e = kn dn0^2 + ks ds0^2``) the mixed-mode toughness is
    ``G_c = ((m_I / GIc)^p + (m_II / GIIc)^p)^(-1/p)`` and ``dmf = 2 G_c dm0 / e``, so
    that the triangle under the effective traction-separation curve is ``G_c``.
    """
    e_i = kn * dn0 * dn0
    e_ii = ks * ds0 * ds0
    energy = e_i + e_ii
    toughness = ((e_i / energy / g_ic) ** p + (e_ii / energy / g_iic) ** p) ** (-1.0 / p)
    dm0 = math.sqrt(dn0 * dn0 + ds0 * ds0)
    # an inadmissible mix (checked in Python for the law) would fail at once
    return dm0, max(2.0 * toughness * dm0 / energy, dm0 * (1.0 + 1e-12))


@kernel
def handover_windows(law):
    """The handover windows ``(s0, s1, c0, c1)`` of the law array (:func:`law_array`)."""
    return np.array([law[FADE0], law[FADE1], law[CORNER0], law[CORNER1]])
