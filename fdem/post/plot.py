"""Figures of a run: the crack pattern and the force-displacement curve (matplotlib)."""

from __future__ import annotations

import numpy as np

from ..cohesive import CohesiveMesh
from ..errors import InvalidInputError

__all__ = ["plot_crack_pattern", "plot_force_displacement"]


def _result(result):
    from ..result import Result

    if not isinstance(result, Result):
        raise InvalidInputError(f"result must be an fdem.Result, got {type(result).__name__}")
    return result


def _positions(result, snapshot):
    if snapshot is not None:
        if "snapshot_positions" not in result.state:
            raise InvalidInputError("this result has no snapshots: run the scene with "
                                    "outputs=('snapshots',)")
        count = len(result.state["snapshot_positions"])
        if (isinstance(snapshot, bool) or not isinstance(snapshot, int | np.integer)
                or not -count <= snapshot < count):
            raise InvalidInputError(f"snapshot must be an integer index of the {count} "
                                    f"snapshots, got {snapshot!r}")
        return (result.state["snapshot_positions"][snapshot],
                result.state["snapshot_failed"][snapshot].astype(bool))
    if "positions" in result.state:
        return result.state["positions"], result.failed
    if "final_positions" in result.state:
        return result.state["final_positions"], result.failed
    if "snapshot_positions" in result.state:
        return result.state["snapshot_positions"][-1], result.failed
    return np.asarray(result.scene.points), result.failed


def plot_crack_pattern(result, snapshot: int | None = None, ax=None):
    """Triangles coloured by fragment, failed cohesive faces drawn in black.

    The deformed positions are those of ``snapshot`` (an index into the snapshots), else
    the final state if the scene kept it, else the last snapshot, else the reference mesh.
    Draws into ``ax`` if given; returns the matplotlib Figure drawn on (as every ``plot_*``
    function of the package does).
    """
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    from .measures import fragments

    positions, failed = _positions(_result(result), snapshot)
    mesh = result.scene.mesh
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5))
    if isinstance(mesh, CohesiveMesh):
        labels = fragments(mesh, failed).labels
    else:
        labels = np.zeros(mesh.n_triangles, dtype=np.int64)
    colours = np.where(labels == 0, 0.0, 1.0 + (labels % 9))
    ax.tripcolor(positions[:, 0] * 1e3, positions[:, 1] * 1e3, mesh.triangles,
                 facecolors=colours, cmap="tab10", vmin=0, vmax=10, edgecolors="none")
    if isinstance(mesh, CohesiveMesh) and failed.any():
        side = mesh.cohesive_side_a[failed]
        segments = positions[side] * 1e3
        ax.add_collection(LineCollection(segments, colors="k", linewidths=0.8))
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    n = int(labels.max()) + 1
    ax.set_title(f"{int(failed.sum())} failed faces, {n} pieces")
    return ax.figure


def plot_force_displacement(result, ax=None):
    """Mean, top and bottom platen forces against platen displacement, peak marked.

    Draws into ``ax`` if given; returns the matplotlib Figure drawn on."""
    import matplotlib.pyplot as plt

    result = _result(result)
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 4))
    d = result.displacement * 1e3
    h = result.history
    ax.plot(d, h["force_top"] * 1e-3, lw=0.6, color="0.6", label="top platen")
    ax.plot(d, h["force_bottom"] * 1e-3, lw=0.6, color="0.3", label="bottom platen")
    ax.plot(d, result.force * 1e-3, lw=1.4, color="C0", label="mean")
    if result.peak.found:
        ax.plot(result.displacement_at_peak * 1e3, result.peak_force * 1e-3, "o", color="C3",
                label=f"first major peak {result.peak_force * 1e-3:.1f} kN/m")
    ax.set_xlabel("platen displacement (mm)")
    ax.set_ylabel("force per unit thickness (kN/m)")
    ax.legend(frameon=False)
    return ax.figure
