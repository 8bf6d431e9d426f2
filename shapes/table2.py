"""The nine target groups of Table 2 of seed 003.

Each group varies one index over three values and holds the other two at the middle
values EI = 0.75, Rd = 0.7, Rg = 0.002 (the paper does not state its baseline; these
are the middle values of the varied ranges). The three middle groups share one target;
each group has its own seed derived from its name, so they are independent samples.
"""

from __future__ import annotations

from dataclasses import dataclass

from .library import seed_from_name

BASELINE = {"EI": 0.75, "Rd": 0.7, "Rg": 0.002}
VALUES = {"EI": (0.6, 0.75, 0.9), "Rd": (0.5, 0.7, 0.9), "Rg": (0.001, 0.002, 0.003)}
#: Particles per group in the paper.
PARTICLES_PER_GROUP = 20


@dataclass(frozen=True)
class TargetGroup:
    """One row of Table 2: a name, its target indices and its seed."""

    name: str
    EI: float
    Rd: float
    Rg: float
    seed: int

    @property
    def targets(self) -> tuple[float, float, float]:
        return (self.EI, self.Rd, self.Rg)


def _groups() -> tuple[TargetGroup, ...]:
    groups = []
    for varied, values in VALUES.items():
        for value in values:
            t = dict(BASELINE, **{varied: value})
            name = f"{varied}={value:g}"
            groups.append(TargetGroup(name, t["EI"], t["Rd"], t["Rg"], seed_from_name(name)))
    return tuple(groups)


TABLE2_GROUPS = _groups()
