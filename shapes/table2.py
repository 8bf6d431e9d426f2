"""The nine target groups of Table 2 of seed 003, under a named design.

Each group varies one index over three values (:data:`VALUES`) and holds the other two at
the baseline of a :class:`Design`. The paper does not state its baseline, so the baseline
is a choice, named and recorded with the results:

- ``"middle"``: EI = 0.75, Rd = 0.7, Rg = 0.002, the middle values of the varied ranges.
  Every group is then as rough as the middle Rg group.
- ``"smooth"``: EI = 0.75 and Rd = 0.7 as in ``"middle"``, and for the groups that do not
  vary Rg the smallest Rg the library generator reaches, under the roughness reading, on
  every one of those groups within eq 25's tolerance 0.05 (``python -m studies designs``,
  ``docs/validation/table2/designs.md``). The paper places its EI groups at the disc's strength, its
  Rd groups above it and every Rg group, 0.001 included, below it, so its EI and Rd groups
  were smoother than Rg = 0.001.

The three groups that share the baseline's target (EI=0.75, Rd=0.7 and, under
``"middle"``, Rg=0.002) are independent samples: each group has its own seed, derived
from its name.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from .errors import InvalidInputError
from .indices import ROUGHNESS_READING, check_reading
from .library import seed_from_name

VALUES = {"EI": (0.6, 0.75, 0.9), "Rd": (0.5, 0.7, 0.9), "Rg": (0.001, 0.002, 0.003)}
#: Particles per group in the paper.
PARTICLES_PER_GROUP = 20


@dataclass(frozen=True)
class TargetGroup:
    """One row of Table 2: a name, its target indices, its seed and the design it belongs
    to ("" for a group defined by hand)."""

    name: str
    EI: float
    Rd: float
    Rg: float
    seed: int
    design: str = field(default="", compare=False)

    @property
    def targets(self) -> tuple[float, float, float]:
        return (self.EI, self.Rd, self.Rg)


@dataclass(frozen=True)
class Design:
    """The baseline of the indices a Table 2 group does not vary.

    ``Rg`` is one value, or one per roughness reading
    (:data:`shapes.ROUGHNESS_READINGS`) where the baseline depends on it; ``source`` says
    where the baseline comes from.
    """

    name: str
    EI: float
    Rd: float
    Rg: float | Mapping[str, float]
    source: str

    def baseline(self, reading: str = ROUGHNESS_READING) -> dict[str, float]:
        """The baseline indices under ``reading``."""
        reading = check_reading(reading)
        rg = self.Rg[reading] if isinstance(self.Rg, Mapping) else self.Rg
        return {"EI": self.EI, "Rd": self.Rd, "Rg": rg}


#: The candidate designs, by name.
DESIGNS = {
    "middle": Design("middle", 0.75, 0.7, 0.002,
                     "the middle values of the varied ranges"),
    "smooth": Design("smooth", 0.75, 0.7, {"moving_average": 1e-4, "lowpass": 3e-4},
                     "EI and Rd: the middle values; Rg: the smallest the library generator "
                     "reaches on every EI and Rd group within tolerance 0.05, under each "
                     "reading (docs/validation/table2/designs.md)"),
}
#: The design of :data:`TABLE2_GROUPS` and of a sweep that names none.
DESIGN = "middle"


def check_design(design) -> str:
    """``design`` if it names one of :data:`DESIGNS`, else :class:`InvalidInputError`."""
    if not isinstance(design, str) or design not in DESIGNS:
        raise InvalidInputError(
            f"design {design!r} is not a Table 2 design; allowed: "
            + ", ".join(f"{name} ({d.source})" for name, d in DESIGNS.items()))
    return design


def table2_groups(design: str = DESIGN,
                  reading: str = ROUGHNESS_READING) -> tuple[TargetGroup, ...]:
    """The nine groups of Table 2 under ``design``, with the baseline it has under the
    roughness ``reading``: EI=0.6, EI=0.75, EI=0.9, Rd=0.5, ..., Rg=0.003."""
    baseline = DESIGNS[check_design(design)].baseline(reading)
    groups = []
    for varied, values in VALUES.items():
        for value in values:
            t = dict(baseline, **{varied: value})
            name = f"{varied}={value:g}"
            groups.append(TargetGroup(name, t["EI"], t["Rd"], t["Rg"], seed_from_name(name),
                                      design))
    return tuple(groups)


#: The groups of the default design, :data:`DESIGN`.
TABLE2_GROUPS = table2_groups()
#: The default design's baseline.
BASELINE = DESIGNS[DESIGN].baseline()
