"""Exceptions raised by :mod:`shapes`.

Bad input is reported with :class:`InvalidInputError`, a :class:`ValueError`, so callers
that only know the standard library can still catch it; a file that cannot be read as
what it claims to be is a :class:`DamagedFileError`. :mod:`fdem` derives its own
exceptions of the same names from these, so ``except shapes.ShapesError`` also catches
what :mod:`fdem` raises on bad contours and files.
"""

from __future__ import annotations

__all__ = ["DamagedFileError", "InvalidContourError", "InvalidInputError", "ShapesError"]


class ShapesError(Exception):
    """Base class of every exception raised on purpose by :mod:`shapes`."""


class InvalidInputError(ShapesError, ValueError):
    """An argument is malformed or out of its domain."""


class InvalidContourError(InvalidInputError):
    """A contour is not a closed simple polygon (open, self-intersecting, non-finite, ...)."""


class DamagedFileError(ShapesError, ValueError):
    """A file is missing, empty, truncated, corrupted, of another kind or of another version.

    The message names the path and what is wrong with it.
    """
