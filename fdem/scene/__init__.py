"""A crushing test as a frozen description: the particle and the items around it.

- :mod:`fdem.scene.base`: :class:`Item`, what every item is;
- :mod:`fdem.scene.items`: :class:`Platens`, :class:`Loading`, :class:`FragmentContact`,
  :class:`Damping`, :class:`Numerics`, :class:`Recording` and :class:`Stop`, each with its
  options, defaults and checks;
- :mod:`fdem.scene.scene`: :class:`Scene`, the particle with one of each item, and the
  arrays a run derives from them;
- :mod:`fdem.scene.builder`: :func:`compression_scene`, the short builder.
"""

from .builder import MESH_SIZE_RANGE, compression_scene, from_flat_options
from .items import (
    BEFORE_OPTIONS,
    CORNER_FACTOR,
    DAMPING,
    DAMPING_WARNING,
    DEFAULT_STOP,
    DEFAULTS,
    FACE_FACTOR,
    ITEMS,
    MAX_HISTORY_POINTS,
    MESH_SIZE,
    OUTPUTS,
    PLATEN_FRICTION,
    PLATEN_SPEED,
    PLATEN_WIDTH,
    RENAMED,
    RENAMED_KEYWORDS,
    SAFETY,
    Damping,
    FragmentContact,
    Item,
    Loading,
    Numerics,
    Platens,
    Recording,
    Stop,
    renamed_hint,
    renamed_keyword,
)
from .scene import CORNER_COMPRESSION, Scene

__all__ = [
    "BEFORE_OPTIONS", "CORNER_COMPRESSION", "CORNER_FACTOR", "DAMPING", "DAMPING_WARNING",
    "DEFAULTS", "DEFAULT_STOP", "FACE_FACTOR", "ITEMS", "MAX_HISTORY_POINTS", "MESH_SIZE",
    "MESH_SIZE_RANGE", "OUTPUTS", "PLATEN_FRICTION", "PLATEN_SPEED", "PLATEN_WIDTH",
    "RENAMED", "RENAMED_KEYWORDS", "SAFETY", "Damping", "FragmentContact", "Item", "Loading",
    "Numerics", "Platens", "Recording", "Scene", "Stop", "compression_scene", "from_flat_options",
    "renamed_hint", "renamed_keyword",
]
