"""Exceptions raised by :mod:`fdem`.

Bad input is reported with subclasses of :class:`ValueError`, so callers that only know
the standard library can still catch it; failures inside a third-party engine (gmsh)
that are not the caller's fault are :class:`MeshingError`.
"""

from __future__ import annotations

from shapes.polygon import InvalidContourError as _ContourError

__all__ = [
    "FdemError",
    "InvalidInputError",
    "InvalidContourError",
    "InvalidMeshError",
    "MeshingError",
]


class FdemError(Exception):
    """Base class of every exception raised on purpose by :mod:`fdem`."""


class InvalidInputError(FdemError, ValueError):
    """An argument is malformed or out of its domain."""


class InvalidContourError(InvalidInputError, _ContourError):
    """A particle contour cannot be meshed (open, self-intersecting, non-finite, ...)."""


class InvalidMeshError(InvalidInputError):
    """Mesh arrays are inconsistent (bad shapes, indices, degenerate or folded triangles)."""


class MeshingError(FdemError, RuntimeError):
    """gmsh failed on an input that passed validation."""
