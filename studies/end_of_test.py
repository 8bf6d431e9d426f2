"""The end of the test: where the fragment count of a crushed particle has settled, read
from the crushing-phase records (``docs/validation/table2/end_of_test.md``).

``python -m studies end-of-test --crushing docs/validation/stability/crushing --out
docs/validation/table2/end_of_test`` reads the records of the crushing-phase family
(:mod:`studies.verification.crushing_phase`: every particle at each post-peak speed, to
15 % platen strain) and of its band (the disc and the reproduction on five perturbed
meshes), and writes ``study.md`` and ``fragments_strain.png``. No run is made: every
record holds every piece's area at 2, 5, 10 and 15 % strain.

A fragment is a piece of area-equivalent diameter ``sqrt(4 A / pi)`` at least
:data:`fdem.post.breakage.MESH_FLOOR` elements of the mesh size across
(:func:`count_fragments`); smaller pieces stay in the mass fractions. The end of test is
the smallest report strain ``s`` at which, for the disc and the reproduction alike, the
mean count over the meshes rises by no more than one standard deviation from ``s`` up to
15 % (:func:`qualifying`, :func:`settled_strain`: ``max over t >= s of mean(t) - mean(s)
<= sd(s)``, the sample standard deviation over the meshes at ``s``); none qualifying
below 15 % means the count has not settled by 15 %, and the report says so.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

import fdem
from fdem.post.breakage import MESH_FLOOR

from .verification.crushing_phase.family import (
    MESH_SIZE,
    REPORT_STRAINS,
    REPRODUCTION,
    band_rows,
    family_rows,
)
from .verification.crushing_phase.report import passing

__all__ = ["count_fragments", "fragment_counts", "mass_median", "qualifying",
           "settled_strain", "write_study"]

#: The particles whose band decides the end of test.
DECIDING = ("disc", REPRODUCTION)
#: The keys of the report strains in a record (``piece_areas_2`` ... ``piece_areas_15``).
KEYS = tuple(f"{100 * s:g}" for s in REPORT_STRAINS)


def count_fragments(areas, mesh_size: float, floor: float = MESH_FLOOR) -> int:
    """Pieces of ``areas`` (m^2) whose area-equivalent diameter ``sqrt(4 A / pi)`` is at
    least ``floor`` times ``mesh_size``."""
    areas = np.asarray(areas, dtype=float)
    return int(np.count_nonzero(np.sqrt(4.0 * areas / math.pi) >= floor * mesh_size))


def mass_median(areas) -> float:
    """The area-equivalent diameter at which half the area (mass) passes, every piece
    counted: the smallest piece size whose cumulative area from the smallest up reaches
    one half (m), on the size distribution of :func:`passing`."""
    areas = np.asarray(areas, dtype=float)
    if not areas.size or not areas.sum() > 0:
        return math.nan
    sizes, fraction = passing(areas)
    return float(sizes[np.searchsorted(fraction, 0.5)])


def fragment_counts(row: dict, mesh_size: float = MESH_SIZE) -> list[int | None]:
    """The fragment count (:func:`count_fragments`) of a crushing-phase record at each
    report strain (None where the record holds no piece areas)."""
    return [None if row.get(f"piece_areas_{key}") is None
            else count_fragments(row[f"piece_areas_{key}"], mesh_size) for key in KEYS]


def qualifying(counts) -> np.ndarray:
    """Per report strain but the last: whether the mean of ``counts`` (meshes x strains)
    rises from it by no more than the standard deviation over the meshes at it (ddof 1),
    up to the last strain."""
    counts = np.asarray(counts, dtype=float)
    if counts.ndim != 2 or counts.shape[0] < 2:
        raise fdem.InvalidInputError("counts must be meshes x strains, two meshes at least")
    mean, sd = counts.mean(axis=0), counts.std(axis=0, ddof=1)
    return np.array([mean[s:].max() - mean[s] <= sd[s] for s in range(counts.shape[1] - 1)])


def settled_strain(*bands) -> int | None:
    """Index of the smallest report strain that qualifies (:func:`qualifying`) for every
    band of ``bands`` alike; None if none does before the last strain (nothing has settled
    before the end of the runs)."""
    if not bands:
        raise fdem.InvalidInputError("give at least one band of counts")
    both = np.logical_and.reduce([qualifying(counts) for counts in bands])
    return int(np.flatnonzero(both)[0]) if both.any() else None


def _members(rows, particle: str, speed: float) -> list[dict]:
    """The band records of ``particle`` at ``speed`` that completed and hold piece areas."""
    return [r for r in rows if r["particle"] == particle and r["speed"] == speed
            and not r.get("error") and None not in fragment_counts(r)]


def _band(rows, particle: str, speed: float) -> np.ndarray | None:
    """Meshes x report strains: the fragment counts of :func:`_members`."""
    counts = [fragment_counts(r) for r in _members(rows, particle, speed)]
    return np.array(counts, dtype=float) if counts else None


def _cell(values, digits: int = 1) -> str:
    """Mean +- sample sd of ``values``, or the one value."""
    values = np.asarray(values, dtype=float)
    if values.size > 1:
        return f"{values.mean():.{digits}f} +- {values.std(ddof=1):.{digits}f}"
    return f"{values.mean():.{digits}f}"


def write_study(crushing: Path, out: Path) -> str:
    """Write ``study.md`` and ``fragments_strain.png`` into ``out`` from the records of
    ``crushing`` (a crushing-phase folder with its ``band``); return the markdown."""
    crushing, out = Path(crushing), Path(out)
    if not (crushing / "cases.jsonl").is_file() and not (crushing / "cases").is_dir():
        raise fdem.InvalidInputError(
            f"{crushing} holds no crushing-phase records (cases.jsonl or cases/): give the "
            "folder of `python -m studies crushing-phase --out`")
    band = band_rows(crushing / "band")
    family = family_rows(crushing)
    strains = " / ".join(KEYS)
    lines = ["# The end of the test: the fragment count against platen strain", "",
             f"Written by `python -m studies end-of-test` from the records of `{crushing}` "
             "(commits and machines as that folder's pages give them). Fragments: pieces at "
             f"least {MESH_FLOOR:g} elements ({MESH_FLOOR * MESH_SIZE * 1e3:g} mm) across; "
             f"counts at {strains} % platen strain.", "",
             "## The band: five perturbed meshes", "",
             f"| particle | speed (m/s) | meshes | N_f at {strains} % | mass median d at "
             "15 % (mm) |", "|---|---|---|---|---|"]
    bands, missing = {}, []
    for particle in DECIDING:
        for speed in sorted({r["speed"] for r in band if r["particle"] == particle}):
            counts = _band(band, particle, speed)
            if counts is None:
                continue
            medians = [mass_median(r["piece_areas_15"]) * 1e3
                       for r in _members(band, particle, speed)]
            lines.append(f"| {particle} | {speed:g} | {len(counts)} | "
                         + " / ".join(_cell(c) for c in counts.T)
                         + f" | {_cell(medians, 2)} |")
        counts = _band(band, particle, 0.1)
        if counts is None or len(counts) < 5:
            missing.append(f"{particle} ({0 if counts is None else len(counts)} of 5 meshes)")
        else:
            bands[particle] = counts
    lines += ["", "## The end of test", ""]
    if missing:
        lines.append("Not decided: the band at 0.1 m/s lacks records with piece areas for "
                     + ", ".join(missing) + ".")
    else:
        for particle, counts in bands.items():
            marks = ", ".join(f"{key} % {'yes' if ok else 'no'}"
                              for key, ok in zip(KEYS, qualifying(counts), strict=False))
            lines.append(f"- {particle}: qualifies at {marks}")
        end = settled_strain(*bands.values())
        lines += ["", f"**End of test: {KEYS[end]} % platen strain.**" if end is not None
                  else "**N_f has not settled by 15 % platen strain**: the Table 2 rerun "
                  "counts at 15 % and says so."]
    lines += ["", "## Every particle of the family at 0.1 m/s after the peak", "",
              f"| particle | N_f at {strains} % | mass median d at 15 % (mm) |",
              "|---|---|---|"]
    for row in family:
        if row["speed"] != 0.1 or row.get("error") or None in fragment_counts(row):
            continue
        lines.append(f"| {row['particle']} | "
                     + " / ".join(str(c) for c in fragment_counts(row))
                     + f" | {mass_median(row['piece_areas_15']) * 1e3:.2f} |")
    text = "\n".join(lines) + "\n"
    out.mkdir(parents=True, exist_ok=True)
    (out / "study.md").write_text(text)
    _figure(band, family, out / "fragments_strain.png")
    return text


def _figure(band, family, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = [100 * s for s in REPORT_STRAINS]
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), sharey=True)
    for particle, colour in zip(DECIDING, ("C0", "C3"), strict=True):
        counts = _band(band, particle, 0.1)
        if counts is not None:
            sd = counts.std(axis=0, ddof=1) if len(counts) > 1 else 0 * counts[0]
            axes[0].errorbar(x, counts.mean(axis=0), yerr=sd, color=colour, capsize=3,
                             marker="o", label=f"{particle} ({len(counts)} meshes)")
    for row in family:
        # a shared baseline particle is drawn once, under the name it ran as
        if (row["speed"] == 0.1 and not row.get("error") and "same_as" not in row
                and None not in fragment_counts(row)):
            index = row["particle"].split("=")[0]
            colour = {"disc": "k", "EI": "C0", "Rd": "C3", "Rg": "C2"}.get(index, "C7")
            axes[1].plot(x, fragment_counts(row), color=colour, alpha=0.6, marker=".")
    for label, colour in (("EI", "C0"), ("Rd", "C3"), ("Rg", "C2"), ("disc", "k")):
        axes[1].plot([], [], color=colour, label=label)
    axes[0].set_title("band: mean +- sd over meshes, 0.1 m/s")
    axes[1].set_title("the family, one run each, 0.1 m/s")
    for ax in axes:
        ax.set_xlabel("platen strain (%)")
        ax.legend(fontsize=8)
    axes[0].set_ylabel(f"fragments (>= {MESH_FLOOR:g} h across)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m studies end-of-test", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--crushing", type=Path, required=True,
                   help="the crushing-phase folder (its records and its band's)")
    p.add_argument("--out", type=Path, required=True, help="folder of the study's page")
    args = p.parse_args(argv)
    print(write_study(args.crushing, args.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
