"""The short builder of a crushing scene: a particle, a rock, a mesh size and the items."""

from __future__ import annotations

import numpy as np

from ..cohesive import CohesiveMesh, insert_cohesive
from ..errors import InvalidInputError
from ..materials import SANDSTONE, Rock
from ..mesh import TriMesh, mesh_contour
from .base import _finite
from .items import (
    DEFAULT_STOP,
    ITEMS,
    MESH_SIZE,
    RENAMED,
    RENAMED_KEYWORDS,
    Damping,
    FragmentContact,
    Loading,
    Numerics,
    Platens,
    Recording,
    Stop,
    renamed_keyword,
)
from .scene import Scene


def from_flat_options(options) -> dict:
    """Keywords of :func:`compression_scene` from options named the flat way of format 2
    result files, older sweep files and the studies' case records (:data:`RENAMED`):
    ``{"friction": 0.2, "mesh_size": 1e-3}`` gives ``{"platens": Platens(friction=0.2),
    "mesh_size": 1e-3}``, and ``cohesive_penalty`` ("table" or alpha) is
    ``cohesive_factor`` (None or alpha). An item given whole is kept, and the flat names
    of it are applied to it."""
    out, fields = {}, {}
    for name, value in options.items():
        if name in RENAMED_KEYWORDS:
            keyword, now = renamed_keyword(name, value)
            out[keyword] = now
        elif name in RENAMED:
            key, field_name = RENAMED[name]
            fields.setdefault(key, {})[field_name] = value
        else:
            out[name] = value
    for item in ITEMS:
        if item.key in fields:
            base = out.get(item.key, item())
            if not isinstance(base, item):
                raise InvalidInputError(f"{item.key} must be an fdem.{item.__name__}, got "
                                        f"{base!r}")
            out[item.key] = base.replace(**fields[item.key])
    return out

__all__ = ["MESH_SIZE_RANGE", "compression_scene", "from_flat_options"]

#: Range of a given ``mesh_size`` relative to a pre-built mesh's own size (the size it was
#: meshed at, else its median edge): inside it the given size is kept (the perturbed-mesh
#: studies give the size they meshed at), outside it the size does not describe the mesh
#: and is refused.
MESH_SIZE_RANGE = (0.7, 1.4)


def _prebuilt_mesh_size(mesh, mesh_size) -> float:
    """The mesh size of a pre-built mesh: the size it was made at if it records one
    (:attr:`TriMesh.size`), else its median edge length; or ``mesh_size`` if that lies
    within :data:`MESH_SIZE_RANGE` of it."""
    if mesh.size is not None:
        reference, what = mesh.size, "the size it was meshed at"
    else:
        tri = mesh.merged() if isinstance(mesh, CohesiveMesh) else mesh
        reference, what = float(np.median(tri.edge_lengths)), "its median edge"
    if mesh_size is None:
        return reference
    h = _finite("mesh_size", mesh_size, positive=True)
    low, high = MESH_SIZE_RANGE
    if not low * reference <= h <= high * reference:
        raise InvalidInputError(
            f"mesh_size {h:.4g} m does not describe this mesh, whose size is {reference:.4g} m "
            f"({what}); give a size within {low:g}-{high:g} times that, or none (that size "
            "is then used)")
    return h


def compression_scene(
    particle,
    material: Rock = SANDSTONE,
    mesh_size: float | None = None,
    *,
    stop: Stop = DEFAULT_STOP,
    platens: Platens | None = None,
    loading: Loading | None = None,
    contact: FragmentContact | None = None,
    damping: Damping | None = None,
    numerics: Numerics | None = None,
    recording: Recording | None = None,
    cohesive: bool = True,
    cohesive_factor: float | None = None,
    elastic_zone: float = 0.0,
    mesh_options: dict | None = None,
) -> Scene:
    """A particle compressed between two rigid platens.

    Parameters
    ----------
    particle : (N, 2) array, TriMesh or CohesiveMesh
        A closed contour in metres (meshed with gmsh at ``mesh_size``), or a mesh.
    material : Rock
        :data:`fdem.SANDSTONE` (Table 1 of seed 003) by default.
    mesh_size : float, optional
        Mesh size h (m): of the contour's mesh (default :data:`MESH_SIZE`, 1 mm), and the h
        of the platen stiffness and of a mesh-objective cohesive penalty. For a pre-built
        mesh the default is the size it was made at (``TriMesh.size``, set by
        :func:`mesh_contour`) or, if it records none, its median edge length; a given size
        must lie within :data:`MESH_SIZE_RANGE` (0.7-1.4) times that.
    stop, platens, loading, contact, damping, numerics, recording
        The scene's items (:mod:`fdem.scene.items`); None (the default) is the item
        with its defaults. A platen stiffness left unset becomes ``E / ((1 - nu^2) h)``.
    cohesive : bool
        A cohesive element on every internal edge (False: an intact elastic body).
    cohesive_factor : float, optional
        None (the default) keeps the material's kn and ks (seed 003's Table 1); a factor
        ``alpha`` sets the mesh-objective ``kn = alpha E / h``, ks in the material's
        ratio.
    elastic_zone : float
        See :class:`Scene`.
    mesh_options : dict, optional
        Keywords of :func:`fdem.mesh_contour` (a contour only).
    """
    if not isinstance(material, Rock):
        raise InvalidInputError(f"material must be an fdem.Rock (fdem.SANDSTONE, say), got "
                                f"{type(material).__name__}")
    if not isinstance(cohesive, bool | np.bool_):
        raise InvalidInputError(f"cohesive must be True or False, got {cohesive!r}")
    factor = None if cohesive_factor is None else _finite(
        "cohesive_factor (None or a factor alpha of kn = alpha E / h)", cohesive_factor,
        positive=True)
    if isinstance(particle, TriMesh | CohesiveMesh):
        if mesh_options:
            raise InvalidInputError("mesh_options apply to a contour; the particle is a mesh "
                                    "already")
        h = _prebuilt_mesh_size(particle, mesh_size)
        mesh = particle
        if isinstance(particle, TriMesh) and cohesive:
            mesh = insert_cohesive(particle)
    else:
        h = _finite("mesh_size", MESH_SIZE if mesh_size is None else mesh_size, positive=True)
        tri = mesh_contour(particle, h, **(mesh_options or {}))
        mesh = insert_cohesive(tri) if cohesive else tri
    law = material.cohesive
    if factor is not None:
        law = law.mesh_objective(material.solid.E, h, factor)
    platens = Platens() if platens is None else platens
    if isinstance(platens, Platens) and platens.stiffness is None:
        platens = platens.replace(stiffness=material.solid.plane_strain_modulus / h)
    # an item not given takes the Scene's default, declared there once
    given = {key: item for key, item in (("loading", loading), ("contact", contact),
                                         ("damping", damping), ("numerics", numerics),
                                         ("recording", recording)) if item is not None}
    return Scene(
        mesh=mesh, solid=material.solid, law=law if isinstance(mesh, CohesiveMesh) else None,
        platens=platens, stop=stop, elastic_zone=elastic_zone,
        info={"mesh_size": h, "cohesive_factor": cohesive_factor}, **given)
