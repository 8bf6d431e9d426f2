"""Progress bars for long work, shown to a person at a terminal.

The long functions (:func:`shapes.generate_library`, :func:`fdem.run`) take
``progress``: ``True`` draws a bar with the time left on stderr (tqdm; nothing when stderr
is not a terminal), a callable is called with the work done so far, ``None`` or ``False``
stays silent.
"""

from __future__ import annotations

import sys
from collections.abc import Callable

from .errors import InvalidInputError

__all__ = ["Bar", "reporter"]


class Bar:
    """A tqdm bar on stderr advanced to an absolute count; off when stderr is no terminal."""

    def __init__(self, total: float, description: str, unit: str) -> None:
        from tqdm import tqdm

        stream = sys.stderr
        self._bar = tqdm(total=total, desc=description, unit=unit, file=stream,
                         disable=not getattr(stream, "isatty", lambda: False)(),
                         leave=False, dynamic_ncols=True)

    def __call__(self, done: float) -> None:
        if done > self._bar.n:
            self._bar.update(done - self._bar.n)

    def close(self) -> None:
        self._bar.close()


def reporter(progress, total: float, description: str, unit: str) -> tuple[Callable | None,
                                                                          Callable[[], None]]:
    """``(update, close)`` for a ``progress`` argument: a :class:`Bar` for True, the
    callable itself, or None for None and False."""
    if progress is True:
        bar = Bar(total, description, unit)
        return bar, bar.close
    if progress is None or progress is False:
        return None, lambda: None
    if not callable(progress):
        raise InvalidInputError(f"progress must be True, False, None or a callable, got "
                                f"{type(progress).__name__}")
    return progress, lambda: None
