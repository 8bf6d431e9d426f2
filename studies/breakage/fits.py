"""Population fits of breakage measures, in the forms the downstream models use.

The measures of one result are :mod:`fdem.post.breakage`'s; this module fits a group of them.
Every fit states its equation and source; all energies are specific (J/kg) unless a
name says kWh/t, all sizes in metres.

Vogel & Peukert (2003, *Powder Technol.* 129; seed 000 eq 14)
    ``P = 1 - exp(-f_Mat x k (W - W_min))`` for ``W > W_min``: the probability that a
    particle of size ``x`` breaks under ``k`` impacts of specific energy ``W``. With
    ``k = 1`` the energy at which a particle breaks is a shifted exponential of rate
    ``f_Mat x``; :func:`vogel_peukert_fit` reads ``f_Mat`` (kg/(J m)) and ``W_min``
    (J/kg; the product ``x W_min`` in J m/kg) from the specific fracture energies of one
    size. Its breakage function (seed 000 eq 25 printed with the ratio inverted):
    ``B(y; x) = (y / x)^q (1 + tanh((y - y') / y')) / 2``, the mass fraction of
    fragments smaller than ``y``.
Tavares (Tavares & King 1998, *Int. J. Miner. Process.* 54; the UFRJ model of EDEM and
Rocky)
    Fracture energies upper-truncated log-normal: ``P(E) = (1 + erf((ln E* - ln E50)
    / (sqrt 2 sigma))) / 2``, ``E* = Emax E / (Emax - E)``; size law
    ``E50(d) = E_inf (1 + (d0 / d)^phi)``.
JKMRC (Napier-Munn et al. 1996)
    ``t10 = A (1 - exp(-b Ecs))``, ``Ecs`` in kWh/t, ``t10`` a fraction here (the
    usual per cent is 100 times it).
size effect
    Weibull's weakest link gives ``sigma ~ d^(-2/m)`` in 2D (the stressed area scales as
    ``d^2``): the log-log slope ``s`` of strength against size gives the apparent
    modulus ``m = -2 / s``. With uniform cohesive properties the scatter is shape, not
    flaws, and the cohesive length ``E G_Ic / tn0^2`` (36 mm for Table 1) is of the
    particle's size, so a deterministic size effect is expected: Bazant's size effect
    law ``sigma_N = B f_t / sqrt(1 + d / d0)`` (Bazant 1984, *J. Eng. Mech.* 110) is
    fitted beside it, and the apparent m must not be read as flaw statistics.
breakage matrix
    On a sieve grid ``x_0 > x_1 > ...`` (ratio sqrt 2 by default), class ``i`` holds the
    pieces with ``x_{i+1} <= size < x_i`` (the sieve convention of
    :func:`fdem.post.breakage.passing`) and the last class is the pan. ``b_ij`` is the mass
    fraction of the fragments of a feed in class ``j`` that fall in class ``i >= j``;
    columns sum to one. Seed 000 mixes two conventions for the diagonal, named here:
    ``"retained"`` (``b_jj`` the fraction left in the feed class: an intact particle has
    the identity column) and ``"excluded"`` (``b_jj = 0`` and the rest renormalised by the
    broken mass: the selection function then counts only what leaves the class; an
    intact particle has no column, NaN).
batch grinding (seed 000 eq 9)
    ``dm_i/dt = -S_i m_i + sum_{j<i} b_ij S_j m_j`` with ``b_jj`` as named, solved by the
    matrix exponential: ``m(t) = expm((B - I) diag(S) t) m(0)``. Columns of ``B`` summing
    to one conserve mass.

Fits to plotting positions use Hazen's ``(i - 1/2) / n``, so that quantile samples of a
distribution give its parameters back exactly.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy import linalg, optimize, special

from fdem.errors import InvalidInputError

__all__ = ["DIAGONALS", "JKFit", "SizeEffectFit", "TavaresFit", "VogelPeukertFit",
           "batch_grinding", "breakage_column", "breakage_matrix", "class_of",
           "hazen_positions", "jk_fit",
           "jk_t10", "size_effect_fit", "size_grid", "tavares_cdf", "tavares_fit",
           "tavares_quantile", "tavares_size_fit", "tavares_size_law",
           "vogel_peukert_breakage", "vogel_peukert_breakage_fit", "vogel_peukert_fit",
           "vogel_peukert_probability", "vogel_peukert_quantile"]

#: The named conventions for the diagonal of the breakage matrix.
DIAGONALS = ("retained", "excluded")


def _sample(values, name: str, minimum: int = 2, positive: bool = True) -> np.ndarray:
    try:
        values = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be numbers") from None
    if values.ndim != 1 or len(values) < minimum or not np.all(np.isfinite(values)) \
            or (positive and not np.all(values > 0)):
        raise InvalidInputError(f"{name} must be a 1D array of at least {minimum} finite"
                                f"{' positive' if positive else ''} values")
    return values


def _positive(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating) \
            or not math.isfinite(value) or value <= 0:
        raise InvalidInputError(f"{name} must be a positive finite number, got {value!r}")
    return float(value)


def hazen_positions(n: int) -> np.ndarray:
    """Hazen's plotting positions ``(i - 1/2) / n``, i = 1..n, of a sorted sample of ``n``."""
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise InvalidInputError(f"n must be an integer >= 1 (the sample size), got {n!r}")
    return (np.arange(1, n + 1) - 0.5) / n


# --- Vogel & Peukert -----------------------------------------------------------------------

class VogelPeukertFit(NamedTuple):
    f_mat: float  # kg/(J m)
    w_min: float  # J/kg
    x_w_min: float  # J m/kg
    size: float  # m
    method: str
    n: int


def vogel_peukert_probability(w, size: float, f_mat: float, w_min: float, k: int = 1):
    """``P = 1 - exp(-f_Mat x k (W - W_min))``, 0 below ``W_min``."""
    w = np.asarray(w, dtype=np.float64)
    rate = _positive("f_mat", f_mat) * _positive("size", size) * _positive("k", k)
    return 1.0 - np.exp(-rate * np.clip(w - w_min, 0.0, None))


def vogel_peukert_quantile(p, size: float, f_mat: float, w_min: float):
    """The specific energy at which a fraction ``p`` of the particles has broken."""
    p = np.asarray(p, dtype=np.float64)
    return w_min - np.log1p(-p) / (_positive("f_mat", f_mat) * _positive("size", size))


def vogel_peukert_fit(energies, size: float, method: str = "regression") -> VogelPeukertFit:
    """``f_Mat`` and ``W_min`` from the specific fracture energies of particles of one
    ``size``. ``"regression"``: ``-ln(1 - P_i) = f_Mat x (E_(i) - W_min)`` on Hazen
    positions, least squares; ``"mle"``: the unbiased maximum-likelihood estimates of a
    shifted exponential, ``W_min = E_min - (mean - E_min) / (n - 1)`` and
    ``f_Mat x = (n - 1) / (n (mean - E_min))``."""
    e = np.sort(_sample(energies, "energies", 3))
    size = _positive("size", size)
    n = len(e)
    if method == "regression":
        z = -np.log1p(-hazen_positions(n))
        slope, intercept = np.polyfit(e, z, 1)
        rate, w_min = slope, -intercept / slope
    elif method == "mle":
        spread = e.mean() - e[0]
        if not spread > 0:
            raise InvalidInputError("the energies are all equal: no spread to fit")
        rate = (n - 1) / (n * spread)
        w_min = e[0] - spread / (n - 1)
    else:
        raise InvalidInputError(f"method must be 'regression' or 'mle', got {method!r}")
    if not rate > 0:
        raise InvalidInputError("the energies do not rise with the breakage probability")
    return VogelPeukertFit(f_mat=float(rate / size), w_min=float(w_min),
                           x_w_min=float(size * w_min), size=size, method=method, n=n)


# --- Tavares -------------------------------------------------------------------------------

class TavaresFit(NamedTuple):
    e50: float  # J/kg
    sigma: float
    emax: float  # J/kg (inf: not truncated)
    n: int


def tavares_cdf(e, e50: float, sigma: float, emax: float = math.inf):
    """``(1 + erf((ln E* - ln E50) / (sqrt 2 sigma))) / 2``, ``E* = Emax E / (Emax - E)``;
    1 from ``Emax`` on."""
    e = np.asarray(e, dtype=np.float64)
    e50, sigma = _positive("e50", e50), _positive("sigma", sigma)
    emax = float(emax)
    with np.errstate(divide="ignore", invalid="ignore"):
        star = e if math.isinf(emax) else emax * e / (emax - e)
        p = 0.5 * (1.0 + special.erf((np.log(star) - math.log(e50)) / (math.sqrt(2) * sigma)))
    p = np.where(e <= 0, 0.0, p)
    return np.where(e >= emax, 1.0, p)


def tavares_quantile(p, e50: float, sigma: float, emax: float = math.inf):
    """The inverse of :func:`tavares_cdf`: ``E = E* Emax / (Emax + E*)``."""
    p = np.asarray(p, dtype=np.float64)
    star = _positive("e50", e50) * np.exp(_positive("sigma", sigma) * math.sqrt(2)
                                          * special.erfinv(2 * p - 1))
    return star if math.isinf(emax) else star * emax / (emax + star)


def _tavares_regression(e, emax):
    star = e if math.isinf(emax) else emax * e / (emax - e)
    z = math.sqrt(2) * special.erfinv(2 * hazen_positions(len(e)) - 1)
    sigma, log_e50 = np.polyfit(z, np.log(star), 1)
    residual = np.log(star) - (log_e50 + sigma * z)
    return float(np.exp(log_e50)), float(sigma), float(np.sum(residual**2))


def tavares_fit(energies) -> TavaresFit:
    """``E50``, ``sigma`` and ``Emax`` from specific fracture energies: for each trial
    ``Emax`` above the largest energy, ``ln E*`` against the normal quantiles of the
    Hazen positions is a straight line (slope sigma, intercept ln E50); ``Emax`` is the
    one of least squared residual (bounded search on ``ln(Emax / E_max_sample - 1)``;
    ``inf`` when no truncation fits better)."""
    e = np.sort(_sample(energies, "energies", 3))
    top = e[-1]

    def cost(t):
        return _tavares_regression(e, top * (1.0 + math.exp(t)))[2]

    best = optimize.minimize_scalar(cost, bounds=(-12.0, 12.0), method="bounded",
                                    options={"xatol": 1e-10})
    untruncated = _tavares_regression(e, math.inf)
    if untruncated[2] <= best.fun:
        return TavaresFit(untruncated[0], untruncated[1], math.inf, len(e))
    emax = top * (1.0 + math.exp(best.x))
    e50, sigma, _ = _tavares_regression(e, emax)
    return TavaresFit(e50, sigma, float(emax), len(e))


def tavares_size_law(d, e_inf: float, d0: float, phi: float):
    """``E50(d) = E_inf (1 + (d0 / d)^phi)``."""
    return _positive("e_inf", e_inf) * (1.0 + (_positive("d0", d0)
                                               / np.asarray(d, dtype=np.float64)) ** phi)


def tavares_size_fit(sizes, e50s) -> tuple[float, float, float]:
    """``(E_inf, d0, phi)`` of :func:`tavares_size_law` by least squares on ``ln E50``
    (at least three sizes)."""
    d = _sample(sizes, "sizes", 3)
    e = _sample(e50s, "e50s", 3)
    if len(d) != len(e):
        raise InvalidInputError("sizes and e50s must have the same length")

    def model(log_d, log_inf, log_d0, phi):
        return log_inf + np.log1p(np.exp(phi * (log_d0 - log_d)))

    guess = (math.log(e.min()), math.log(np.median(d)), 1.0)
    (log_inf, log_d0, phi), _ = optimize.curve_fit(model, np.log(d), np.log(e), p0=guess,
                                                   maxfev=20000)
    return float(np.exp(log_inf)), float(np.exp(log_d0)), float(phi)


# --- JKMRC ---------------------------------------------------------------------------------

class JKFit(NamedTuple):
    A: float  # fraction (t10 at infinite energy)
    b: float  # t/kWh
    n: int


def jk_t10(ecs_kwh_per_t, A: float, b: float):
    """``t10 = A (1 - exp(-b Ecs))`` (a fraction; ``Ecs`` in kWh/t)."""
    return _positive("A", A) * (1.0 - np.exp(-_positive("b", b)
                                             * np.asarray(ecs_kwh_per_t, dtype=np.float64)))


def jk_fit(ecs_kwh_per_t, t10) -> JKFit:
    """``A`` and ``b`` by least squares on t10 (NaN t10, below the mesh floor, left out)."""
    ecs = _sample(ecs_kwh_per_t, "ecs_kwh_per_t", 2, positive=False)
    t = np.asarray(t10, dtype=np.float64)
    if t.shape != ecs.shape:
        raise InvalidInputError("ecs_kwh_per_t and t10 must have the same length")
    keep = np.isfinite(t)
    ecs, t = ecs[keep], t[keep]
    if len(t) < 2 or not np.all(ecs >= 0) or not np.all((t >= 0) & (t <= 1)):
        raise InvalidInputError("need at least two finite t10 in [0, 1] at energies >= 0")
    guess = (max(t.max() * 1.2, 1e-3), 1.0 / max(np.median(ecs), 1e-12))
    (A, b), _ = optimize.curve_fit(lambda x, A, b: A * (1 - np.exp(-b * x)), ecs, t,
                                   p0=guess, bounds=([0, 0], [1, np.inf]), maxfev=20000)
    return JKFit(float(A), float(b), len(t))


# --- size effect ---------------------------------------------------------------------------

class SizeEffectFit(NamedTuple):
    exponent: float  # d ln sigma / d ln d
    apparent_m: float  # -2 / exponent (2D): not flaw statistics here
    bazant_strength: float  # B f_t, Pa
    bazant_d0: float  # m
    n: int


def size_effect_fit(sizes, strengths) -> SizeEffectFit:
    """The log-log slope of strength against size, its apparent 2D Weibull modulus, and
    Bazant's law fitted as the straight line ``1 / sigma^2 = (1 + d / d0) / (B f_t)^2``
    in ``d``."""
    d = _sample(sizes, "sizes", 2)
    s = _sample(strengths, "strengths", 2)
    if len(d) != len(s) or len(np.unique(d)) < 2:
        raise InvalidInputError("sizes and strengths must have one length and two sizes")
    exponent = float(np.polyfit(np.log(d), np.log(s), 1)[0])
    c, a = np.polyfit(d, 1.0 / s**2, 1)
    strength = float(1.0 / math.sqrt(a)) if a > 0 else math.nan
    d0 = float(a / c) if a > 0 and c > 0 else math.nan
    m = -2.0 / exponent if exponent < 0 else math.inf
    return SizeEffectFit(exponent, m, strength, d0, len(d))


# --- breakage matrix -----------------------------------------------------------------------

def size_grid(top: float, n_classes: int, ratio: float = math.sqrt(2)) -> np.ndarray:
    """Sieve sizes ``top, top / ratio, ...`` (``n_classes`` of them, descending): class
    ``i`` lies between sieve ``i + 1`` and sieve ``i``, the last class is the pan."""
    top, ratio = _positive("top", top), _positive("ratio", ratio)
    if ratio <= 1 or isinstance(n_classes, bool) or not isinstance(n_classes, int) \
            or n_classes < 1:
        raise InvalidInputError("ratio must exceed 1 and n_classes be a positive integer")
    return top / ratio ** np.arange(n_classes)


def class_of(sizes, grid) -> np.ndarray:
    """The class of each size on ``grid`` (:func:`size_grid`): ``i`` for
    ``grid[i + 1] <= size < grid[i]``, the last index for the pan; a size at or above
    ``grid[0]`` is refused."""
    sizes = _sample(sizes, "sizes", 1, positive=False)
    grid = np.asarray(grid, dtype=np.float64)
    if grid.ndim != 1 or not len(grid) or np.any(np.diff(grid) >= 0) or grid[-1] <= 0:
        raise InvalidInputError("grid must be positive sieve sizes, descending")
    if np.any(sizes >= grid[0]) or np.any(sizes < 0):
        raise InvalidInputError(f"sizes must lie in [0, {grid[0]:g}) (the top sieve)")
    # the sieves a piece passes, less one, is its class (past the last sieve: the pan)
    return np.minimum(np.sum(sizes[:, None] < grid[None, :], axis=1) - 1, len(grid) - 1)


def breakage_column(sizes, areas, d0: float, grid, diagonal: str = "retained"):
    """Column ``j`` (the class of the feed size ``d0``) of the breakage matrix from one
    particle's pieces: ``(j, column)``, the column over every class of ``grid``."""
    if diagonal not in DIAGONALS:
        raise InvalidInputError(f"diagonal must be one of {DIAGONALS}, got {diagonal!r}")
    areas = _sample(areas, "areas", 1, positive=False)
    j = int(class_of([d0], grid)[0])
    classes = class_of(sizes, grid)
    if len(classes) != len(areas) or not np.all(areas >= 0) or not areas.sum() > 0:
        raise InvalidInputError("sizes and areas must have one length and a positive total")
    if np.any(classes < j):
        raise InvalidInputError("a piece is larger than the feed's class")
    column = np.bincount(classes, weights=areas, minlength=len(grid)) / areas.sum()
    if diagonal == "excluded":
        broken = 1.0 - column[j]
        column = column / broken if broken > 1e-12 else np.full(len(grid), np.nan)
        column[j] = 0.0 if broken > 1e-12 else np.nan
    return j, column


def breakage_matrix(columns: dict, n_classes: int, self_similar: bool = False):
    """The lower-triangular ``b_ij`` from measured ``columns`` (``{j: column}``); other
    columns NaN, or with ``self_similar`` those finer than a measured one shifted from
    the nearest coarser measured column ``k`` (``b_ij = b_{i-j+k, k}``: the assumption
    that the breakage function depends on the size ratio only), the mass shifted past
    the pan added to the pan. A column coarser than every measured one stays NaN: the
    pan's sizes are unknown, so it cannot be shifted up."""
    if not columns:
        raise InvalidInputError("need at least one measured column")
    b = np.full((n_classes, n_classes), np.nan)
    for j, column in columns.items():
        column = np.asarray(column, dtype=np.float64)
        if column.shape != (n_classes,) or not 0 <= j < n_classes:
            raise InvalidInputError(f"column {j} must have {n_classes} entries")
        b[:, j] = column
    if self_similar:
        measured = sorted(columns)
        for j in range(n_classes):
            coarser = [k for k in measured if k < j]
            if j in columns or not coarser:
                continue
            k = coarser[-1]
            column = np.zeros(n_classes)
            np.add.at(column, np.minimum(np.arange(n_classes) + (j - k), n_classes - 1),
                      np.nan_to_num(b[:, k]))
            b[:, j] = column
    return b


def vogel_peukert_breakage(y, x: float, q: float, y_prime: float):
    """``B(y; x) = (y / x)^q (1 + tanh((y - y') / y')) / 2`` (cumulative, seed 000
    eq 25 with the ratio as it must be: ``y < x``)."""
    y = np.asarray(y, dtype=np.float64)
    return (y / _positive("x", x)) ** _positive("q", q) \
        * 0.5 * (1.0 + np.tanh((y - y_prime) / _positive("y_prime", y_prime)))


def vogel_peukert_breakage_fit(y, x: float, cumulative) -> tuple[float, float]:
    """``(q, y')`` of :func:`vogel_peukert_breakage` by least squares on the cumulative
    mass fractions ``cumulative`` at sizes ``y`` below the feed size ``x``."""
    y = _sample(y, "y", 2)
    c = _sample(cumulative, "cumulative", 2, positive=False)
    x = _positive("x", x)
    if len(y) != len(c) or np.any(y >= x) or np.any((c < 0) | (c > 1)):
        raise InvalidInputError("y must lie below x, one cumulative fraction in [0, 1] each")
    (q, y_prime), _ = optimize.curve_fit(
        lambda s, q, yp: (s / x) ** q * 0.5 * (1 + np.tanh((s - yp) / yp)), y, c,
        p0=(1.0, float(np.median(y))), bounds=([1e-6, 1e-12 * x], [50.0, 10 * x]),
        maxfev=20000)
    return float(q), float(y_prime)


# --- batch grinding ------------------------------------------------------------------------

def batch_grinding(masses, selection, b, times):
    """``m(t) = expm((B - I) diag(S) t) m(0)`` at each of ``times``: rows of class
    masses. ``b`` lower triangular with columns summing to one (either diagonal
    convention), ``selection`` the rates ``S_i`` (1/s)."""
    m0 = _sample(masses, "masses", 1, positive=False)
    s = _sample(selection, "selection", len(m0), positive=False)
    b = np.asarray(b, dtype=np.float64)
    n = len(m0)
    if len(s) != n or b.shape != (n, n) or not np.all(np.isfinite(b)) \
            or np.any(np.triu(b, 1) != 0) or np.any(b < 0) or np.any(s < 0):
        raise InvalidInputError("need masses and rates of one length n >= 0 and a finite "
                                "lower-triangular b of shape (n, n) >= 0")
    if not np.allclose(b.sum(axis=0)[s > 0], 1.0, rtol=0, atol=1e-9):
        raise InvalidInputError("the columns of b of classes that break must sum to one")
    t = _sample(times, "times", 1, positive=False)
    rate = (b - np.eye(n)) * s[None, :]
    return np.array([linalg.expm(rate * ti) @ m0 for ti in t])
