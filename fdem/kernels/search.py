"""The candidate pairs of fragment contact (numba kernels): a cell grid of the triangles'
boxes, the test that decides when it is rebuilt, and the copies of the original corners
each pair shares (what the handover weight reads)."""

from __future__ import annotations

import numpy as np

from ..config import outlined
from .overlap import min3

__all__ = ["candidate_pairs", "moved_beyond", "shared_copies"]


def shared_copies(pairs: np.ndarray, triangles: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """(pairs, 4) int64 copies of the original corners each pair (contactor, target)
    shares: the target's node and the contactor's of the first shared corner, then of the
    second (an edge), -1 where none (the target's corners in order, then the
    contactor's). ``corners`` (m, 3) holds each triangle corner's original-mesh node.

    Found once per candidate list, so that a step reads a pair's copies in place of
    comparing corners."""
    copies = np.full((len(pairs), 4), -1, dtype=np.int64)
    _shared_copies(np.ascontiguousarray(pairs, dtype=np.int64), triangles, corners, copies)
    return copies


@outlined
def _shared_copies(pairs, triangles, corners, copies):
    for p in range(len(pairs)):
        c = pairs[p, 0]
        t = pairs[p, 1]
        q = 0
        for u in range(3):
            for w in range(3):
                if corners[t, u] == corners[c, w] and q < 4:
                    copies[p, q] = triangles[t, u]
                    copies[p, q + 1] = triangles[c, w]
                    q += 2



@outlined
def moved_beyond(x, reference, nodes, distance):
    """True if a node of ``nodes`` moved more than ``distance`` from ``reference``."""
    limit = distance * distance
    for j in range(len(nodes)):
        i = nodes[j]
        dx = x[i, 0] - reference[j, 0]
        dy = x[i, 1] - reference[j, 1]
        if dx * dx + dy * dy > limit:
            return True
    return False


@outlined
def candidate_pairs(x, free, triangles, skin):
    """(contactor, target) pairs, both ways, of triangles whose boxes, each grown by half
    the ``skin``, overlap (a cell grid), of which at least one is ``free`` (has a free
    face); sorted by (contactor, target).

    A triangle without a free face is a candidate beside a free one: when its first face
    frees, its pairs are already in the list, so a triangle it overlaps by then (one that
    shares only a corner with it, across an opened fan) does not enter the contact with
    its whole overlap at once."""
    n = len(triangles)
    box = np.empty((n, 4))
    size = 0.0
    for t in range(n):
        xs0 = x[triangles[t, 0], 0]
        xs1 = x[triangles[t, 1], 0]
        xs2 = x[triangles[t, 2], 0]
        ys0 = x[triangles[t, 0], 1]
        ys1 = x[triangles[t, 1], 1]
        ys2 = x[triangles[t, 2], 1]
        box[t, 0] = min3(xs0, xs1, xs2) - 0.5 * skin
        box[t, 1] = min3(ys0, ys1, ys2) - 0.5 * skin
        box[t, 2] = max(xs0, max(xs1, xs2)) + 0.5 * skin
        box[t, 3] = max(ys0, max(ys1, ys2)) + 0.5 * skin
        size = max(size, max(box[t, 2] - box[t, 0], box[t, 3] - box[t, 1]))
    x0 = box[:, 0].min()
    y0 = box[:, 1].min()
    nx = int((box[:, 2].max() - x0) / size) + 1
    ny = int((box[:, 3].max() - y0) / size) + 1
    # each box in the cell of its lower corner; boxes are at most one cell wide, so a box
    # meets only boxes of its own and the eight neighbouring cells
    cell = np.empty(n, dtype=np.int64)
    for t in range(n):
        cell[t] = int((box[t, 0] - x0) / size) * ny + int((box[t, 1] - y0) / size)
    order = np.argsort(cell, kind="mergesort")
    start = np.zeros(nx * ny + 1, dtype=np.int64)
    for t in range(n):
        start[cell[t] + 1] += 1
    for q in range(nx * ny):
        start[q + 1] += start[q]
    found = []
    for c in range(n):
        if not free[c]:
            continue
        cx = int((box[c, 0] - x0) / size)
        cy = int((box[c, 1] - y0) / size)
        for gx in range(max(cx - 1, 0), min(cx + 1, nx - 1) + 1):
            for gy in range(max(cy - 1, 0), min(cy + 1, ny - 1) + 1):
                q = gx * ny + gy
                for m in range(start[q], start[q + 1]):
                    t = order[m]
                    if t == c:
                        continue
                    if box[t, 0] > box[c, 2] or box[t, 2] < box[c, 0] or box[t, 1] > box[c, 3] \
                            or box[t, 3] < box[c, 1]:
                        continue
                    found.append((c, t))
                    if not free[t]:
                        # a free target finds this pair itself, the other way round
                        found.append((t, c))
    pairs = np.empty((len(found), 2), dtype=np.int64)
    for p in range(len(found)):
        pairs[p, 0] = found[p][0]
        pairs[p, 1] = found[p][1]
    if len(found) > 1:
        keys = pairs[:, 0] * len(triangles) + pairs[:, 1]
        pairs = pairs[np.argsort(keys, kind="mergesort")]
    return pairs
