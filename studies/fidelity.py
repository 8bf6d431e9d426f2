"""How faithfully a Table 2 run reproduces seed 003: the candidates and the criterion
that chooses among them, fixed before any pilot runs.

Candidates (:data:`CANDIDATES`): every Table 2 design (:data:`shapes.DESIGNS`) under
every roughness reading (:data:`shapes.ROUGHNESS_READINGS`). A pilot crushes all nine
groups of each, at least :data:`PILOT_PARTICLES` particles per group, at the Table 2
settings, and the disc on :data:`DISC_MESHES` perturbed meshes under the same settings.

The criterion (:func:`statements`): ten atomic statements of the paper, each judged on
90 % percentile-bootstrap intervals (:func:`studies.report.bootstrap_interval` for a
group mean, independent resampling of both groups for a difference of means). "The disc"
is the mean strength of the perturbed disc meshes.

- a1: EI 0.9 and EI 0.6 do not differ in strength (the interval of the difference
  contains 0);
- a2: each EI group's interval lies inside +-15 % of the disc;
- b1: strength rises from Rd 0.5 to Rd 0.9 (the interval of the difference lies above 0);
- b2: each Rd group's interval lies wholly above the disc;
- c1: strength falls from Rg 0.001 to Rg 0.003 (the interval lies below 0);
- c2: each Rg group's interval lies wholly below the disc;
- d: the slope of F_D on strength is negative, both for the intact and the broken F_D
  (both bootstrap slope intervals below 0);
- e1: the fragment number rises from Rd 0.5 to Rd 0.9;
- e2: the fragment number falls from Rg 0.001 to Rg 0.003;
- f: the elastic energy at the first major peak falls from Rg 0.001 to Rg 0.003.

The default combination is the one that holds the most statements (:func:`choose`);
ties go to the one whose amplitude spectrum deviates least from one power law fitted
over 2 <= n <= 20 (:func:`spectrum_deviation`). The outlines of natural sand grains follow
one inverse power law in n over that range, with no step at n = 16: Barclay, D. R. &
Buckingham, M. J. (2009), "On the shapes of natural sand grains", J. Geophys. Res. 114,
B02209, doi:10.1029/2008JB005993 (the power spectra of grains from about a dozen desert,
beach and seabed sites all vary as n^(-10/3) for 2 <= n <= 20).
"""

from __future__ import annotations

import itertools
import math

import numpy as np

import shapes
from fdem.errors import InvalidInputError
from shapes.indices import radial_signal
from shapes.polygon import normalized_contour

from .report import GroupSummary, bootstrap_interval, difference_interval
from .strength_fractal import fractal_strength_relation

__all__ = ["CANDIDATES", "STATEMENTS", "choose", "held_count", "spectrum_deviation",
           "statements"]

#: Every (design, reading) a pilot runs, in this order.
CANDIDATES = tuple(itertools.product(shapes.DESIGNS, shapes.ROUGHNESS_READINGS))
#: Fewest particles per group of a pilot, and the perturbed disc meshes beside it.
PILOT_PARTICLES = 5
DISC_MESHES = 5
#: Confidence of every interval, and the band of a2 around the disc.
CONFIDENCE = 0.90
EI_BAND = 0.15
#: Harmonics of the power-law fit of the tie-break.
SPECTRUM_HARMONICS = (2, 20)
#: The statements, in the order :func:`statements` returns them.
STATEMENTS = {
    "a1": "EI 0.9 and EI 0.6 do not differ in strength",
    "a2": "each EI group lies within 15 % of the disc",
    "b1": "strength rises from Rd 0.5 to Rd 0.9",
    "b2": "each Rd group lies above the disc",
    "c1": "strength falls from Rg 0.001 to Rg 0.003",
    "c2": "each Rg group lies below the disc",
    "d": "F_D falls as strength rises, intact and broken",
    "e1": "the fragment number rises from Rd 0.5 to Rd 0.9",
    "e2": "the fragment number falls from Rg 0.001 to Rg 0.003",
    "f": "the elastic energy at peak falls from Rg 0.001 to Rg 0.003",
}


def _named(summaries) -> dict[str, GroupSummary]:
    if not all(isinstance(s, GroupSummary) for s in summaries):
        raise InvalidInputError("summaries must be those of studies.report.group_summaries")
    return {s.name: s for s in summaries}


def statements(summaries, disc: float, seed: int = 0) -> list[dict]:
    """The ten statements of the criterion (module docstring) on one run's
    ``summaries`` (:func:`studies.report.group_summaries`, strengths in Pa) against the
    disc's mean strength ``disc`` (Pa).

    Each is a dict: ``id``, ``statement``, ``held`` (True, False, or None where a group
    it needs has fewer than two values) and ``evidence`` (the intervals, as text).
    """
    if not (isinstance(disc, int | float) and math.isfinite(disc) and disc > 0):
        raise InvalidInputError(f"disc must be the disc's mean strength in Pa (> 0), "
                                f"got {disc!r}")
    groups = _named(summaries)
    out = []

    def add(key, held, evidence):
        out.append({"id": key, "statement": STATEMENTS[key], "held": held,
                    "evidence": evidence})

    def difference(first, last, field, sign, scale, unit):
        a, b = (getattr(groups[g], field) if g in groups else np.array([])
                for g in (first, last))
        low, high = difference_interval(a, b, CONFIDENCE, seed=seed)
        if not (math.isfinite(low) and math.isfinite(high)):
            return None, f"{last} - {first}: too few values"
        held = (low <= 0.0 <= high) if sign == 0 else (low > 0.0 if sign > 0 else high < 0.0)
        return held, f"{last} - {first}: [{low * scale:+.3g}, {high * scale:+.3g}]{unit}"

    def each(names, test, text):
        parts, verdicts = [], []
        for name in names:
            s = groups.get(name)
            low, high = (bootstrap_interval(s.strengths, confidence=CONFIDENCE, seed=seed)
                         if s is not None else (math.nan, math.nan))
            if not (math.isfinite(low) and math.isfinite(high)):
                verdicts.append(None)
                parts.append(f"{name}: too few values")
                continue
            verdicts.append(bool(test(low, high)))
            parts.append(f"{name} [{low / disc:.2f}, {high / disc:.2f}]")
        held = None if None in verdicts else all(verdicts)
        return held, f"{text}; " + ", ".join(parts)

    add("a1", *difference("EI=0.6", "EI=0.9", "strengths", 0, 1e-6, " MPa"))
    add("a2", *each(("EI=0.6", "EI=0.75", "EI=0.9"),
                    lambda lo, hi: lo >= (1 - EI_BAND) * disc and hi <= (1 + EI_BAND) * disc,
                    "intervals over the disc"))
    add("b1", *difference("Rd=0.5", "Rd=0.9", "strengths", +1, 1e-6, " MPa"))
    add("b2", *each(("Rd=0.5", "Rd=0.7", "Rd=0.9"), lambda lo, hi: lo > disc,
                    "intervals over the disc"))
    add("c1", *difference("Rg=0.001", "Rg=0.003", "strengths", -1, 1e-6, " MPa"))
    add("c2", *each(("Rg=0.001", "Rg=0.002", "Rg=0.003"), lambda lo, hi: hi < disc,
                    "intervals over the disc"))
    strengths = np.concatenate([s.strengths for s in summaries]) if summaries else np.array([])
    slopes, verdicts = [], []
    for label, field in (("intact", "fd_intact"), ("broken", "fd_broken")):
        fd = (np.concatenate([getattr(s, field) for s in summaries]) if summaries
              else np.array([]))
        try:
            rel = fractal_strength_relation(strengths * 1e-6, fd, CONFIDENCE, seed=seed)
        except InvalidInputError:
            verdicts.append(None)
            slopes.append(f"{label}: too few values")
            continue
        low, high = rel.slope_interval
        verdicts.append(bool(high < 0.0))
        slopes.append(f"{label} [{low:+.3g}, {high:+.3g}] /MPa")
    add("d", None if None in verdicts else all(verdicts), "slopes: " + ", ".join(slopes))
    add("e1", *difference("Rd=0.5", "Rd=0.9", "fragments", +1, 1.0, ""))
    add("e2", *difference("Rg=0.001", "Rg=0.003", "fragments", -1, 1.0, ""))
    add("f", *difference("Rg=0.001", "Rg=0.003", "energy", -1, 1.0, " J/m"))
    return out


def held_count(judged) -> int:
    """The number of statements held (a statement that could not be judged is not)."""
    try:
        return sum(1 for s in judged if s["held"] is True)
    except (TypeError, KeyError):
        raise InvalidInputError("judged must be the list statements() returns") from None


def spectrum_deviation(contours, harmonics=SPECTRUM_HARMONICS) -> float:
    """RMS deviation, in log10, of the mean amplitude spectrum of ``contours`` from the
    power law fitted to it over ``harmonics`` (inclusive).

    The spectrum of a contour is the amplitude of each polar harmonic of r(theta) about
    its centroid over the mean radius, ``2 |c_n| / c_0`` of the discrete Fourier
    transform; the mean is the geometric mean over the contours. Zero for a pure power
    law; a step in the spectrum raises it.
    """
    lo, hi = harmonics
    if not (isinstance(lo, int) and isinstance(hi, int) and 1 <= lo < hi - 1):
        raise InvalidInputError(f"harmonics must be two integers 1 <= lo < hi - 1, "
                                f"got {harmonics!r}")
    logs = []
    for contour in contours:
        signal = radial_signal(normalized_contour(contour))
        c = np.fft.rfft(signal.r)
        if c.size <= hi:
            raise InvalidInputError(f"a contour sampled at {signal.r.size} angles has no "
                                    f"harmonic {hi}")
        amplitude = 2.0 * np.abs(c[lo:hi + 1]) / abs(c[0])
        logs.append(np.log10(np.maximum(amplitude, np.finfo(float).tiny)))
    if not logs:
        raise InvalidInputError("contours is empty")
    mean = np.mean(logs, axis=0)
    n = np.log10(np.arange(lo, hi + 1))
    slope, intercept = np.polyfit(n, mean, 1)
    return float(np.sqrt(np.mean((mean - (slope * n + intercept)) ** 2)))


def choose(results: dict) -> tuple:
    """The candidate the criterion picks from ``results``, ``{candidate: (judged
    statements, spectrum deviation)}``: the most statements held, then the smallest
    deviation."""
    if not isinstance(results, dict) or not results:
        raise InvalidInputError("results must be a non-empty {candidate: (statements, "
                                "spectrum deviation)} dict")
    return min(results, key=lambda c: (-held_count(results[c][0]), results[c][1]))
