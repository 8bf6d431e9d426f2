"""Where each node finds its forces in the solver's force buffer (a part of :class:`Scene`)."""

from __future__ import annotations

from functools import cached_property

import numpy as np

from ..kernels.triangle import corner_major

__all__ = ["ForceLayout"]


class ForceLayout:
    """The force rows of a scene's nodes; mixed into :class:`fdem.scene.Scene`, whose
    mesh, contact nodes and sizes it reads."""

    @cached_property
    def force_slots(self) -> tuple[np.ndarray, np.ndarray]:
        """CSR (ptr, rows) of the force rows each node sums, in the row-major numbering
        (triangle ``t`` rows ``3 t + a``, cohesive element ``k`` rows ``R_c + 4 k + r``,
        then the platen contacts) of :mod:`studies.verification.numpy_step`."""
        tri = self.triangles.ravel()
        nodes = [tri]
        rows = [np.arange(len(tri))]
        row = len(tri)
        if self.n_cohesive:
            m = self.mesh
            coh = np.column_stack([m.cohesive_side_a, m.cohesive_side_b]).ravel()
            nodes.append(coh)
            rows.append(row + np.arange(len(coh)))
            row += len(coh)
        nodes.append(self.contact_nodes)
        rows.append(row + np.arange(len(self.contact_nodes)))
        nodes = np.concatenate(nodes)
        rows = np.concatenate(rows)
        order = np.lexsort((rows, nodes))
        ptr = np.zeros(self.n_nodes + 1, dtype=np.int64)
        np.cumsum(np.bincount(nodes, minlength=self.n_nodes), out=ptr[1:])
        return ptr, rows[order].astype(np.int64)

    @cached_property
    def force_table(self) -> np.ndarray:
        """Fixed-width (n, s) int32 rows of the solver's force buffer that each node sums,
        padded with the zero row.

        The buffer is component-major (2, rows) (:mod:`fdem.kernels.step`): row
        ``a m + t`` for corner ``a`` of triangle ``t``, ``R_c + r n_k + k`` for node ``r``
        of cohesive element ``k``, ``R_p + j`` for platen contact ``j``. A node sums its
        rows in the order of :attr:`force_slots`. In a corner-major mesh
        (:func:`fdem.kernels.triangle.corner_major`) node ``i``'s triangle row is row
        ``i``, which the solver adds first without the table: the table leaves it out.

        A cohesive element before onset writes only the forces on its side-A nodes (rows
        ``r = 0, 1``), and side B's are their negatives: a side-B node's entry is
        ``~(R_c + r n_k + k)`` (negative), the row read negated. The solver points it to
        the node's own row ``R_c + (r + 2) n_k + k`` once the element is past onset
        (:func:`fdem.kernels.step.advance`), so it changes a copy of this table.
        """
        ptr, rows = self.force_slots
        m, n_k = self.n_triangles, self.n_cohesive
        if corner_major(self.triangles, self.n_nodes):
            # each node's first row is its triangle's, row = node: the solver adds it
            # without the table
            ptr = ptr - np.arange(len(ptr))
            rows = rows[rows >= 3 * m]
        counts = np.diff(ptr)
        width = max(1, int(counts.max()))
        r_c = 3 * m
        r_p = r_c + 4 * n_k
        triangle = rows < r_c
        cohesive = ~triangle & (rows < r_p)
        mapped = rows.copy()
        mapped[triangle] = (rows[triangle] % 3) * m + rows[triangle] // 3
        local = rows[cohesive] - r_c
        mapped[cohesive] = r_c + (local % 4) * n_k + local // 4
        side_b = np.zeros(len(rows), dtype=bool)
        side_b[cohesive] = local % 4 >= 2
        mapped[side_b] = ~(mapped[side_b] - 2 * n_k)
        table = np.full((self.n_nodes, width), self.buffer_rows - 1, dtype=np.int32)
        position = np.arange(len(rows)) - np.repeat(ptr[:-1], counts)
        nodes = np.repeat(np.arange(self.n_nodes), counts)
        table[nodes, position] = mapped
        return table

    @property
    def buffer_rows(self) -> int:
        """Rows of the force buffer; the last one is never written (zero padding)."""
        return 3 * self.n_triangles + 4 * self.n_cohesive + len(self.contact_nodes) + 1

