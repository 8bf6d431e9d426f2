"""What the bad-input tables share (tests/test_bad_input.py, bad_input_fdem.py,
bad_input_studies.py): the inputs the rows are built from and the rows of damaged files."""

from __future__ import annotations

import inspect
import math
from pathlib import Path

import numpy as np

import fdem
import shapes

NAN, INF = math.nan, math.inf


def inputs(f) -> dict:
    """The inputs the rows are built from: the fixture's files and a few shapes."""
    C, M, R, L = f["contour"], f["mesh"], f["result"], f["library"]
    CM = fdem.insert_cohesive(M)
    scene = fdem.compression_scene(M, mesh_size=2.5e-3)
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float) * 0.01
    bowtie = np.array([[0, 0], [1, 1], [1, 0], [0, 1]], float) * 0.01
    mm = shapes.disc(0.01, 64) * 1000  # a contour in millimetres
    e, law = fdem.SANDSTONE.solid, fdem.SANDSTONE.cohesive
    good_law = dict(kn=law.kn, ks=law.ks, tn0=law.tn0, ts0=law.ts0, GIc=law.GIc,
                    GIIc=law.GIIc)
    return {"C": C, "M": M, "R": R, "L": L, "CM": CM, "scene": scene, "square": square,
            "bowtie": bowtie, "mm": mm, "e": e, "law": law, "good_law": good_law}


def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def damaged_file_rows(files, kind: str, loader) -> list:
    return [(f"{kind} {how}", (lambda p=path: loader(p)))
            for (k, how), path in files["damaged"].items() if k == kind]


def no_arguments(function):
    """A function without parameters takes no input to get wrong: checked by its signature."""
    if inspect.signature(function).parameters:
        raise AssertionError(f"{function.__name__} takes parameters: give it rows")
    raise fdem.InvalidInputError("no parameters")
