"""The results table of a sweep: one checksummed line per case, crash-safe, resumable.

``results.csv`` has the columns :func:`table_columns`: the inputs of the case, one column
per solver key (``solver.<keyword>`` for the builder's keywords, ``<item>.<field>`` for
the items' fields, :mod:`studies.sweep.options`) with the value the case ran with, its
measures, ``error``, ``result_file``, ``result_crc32`` and ``crc32``, the CRC-32 of the rest
of the line. A table written before the items (its solver columns flat,
``solver.friction``, ``solver.stop``) is read through :func:`_upgraded_cells`, not resumed.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import io
import json
import logging
import math
import numbers
import os
import zlib
from collections.abc import Mapping
from pathlib import Path

import numpy as np

import fdem
from fdem.scene import BEFORE_OPTIONS, RENAMED, RENAMED_KEYWORDS, renamed_keyword

from .options import BUILDER, SOLVER_DEFAULTS, SOLVER_OPTIONS, crush_settings

__all__ = ["TABLE", "TIMING_COLUMNS", "crush_options", "read_table", "table_columns"]

log = logging.getLogger(__name__)

TABLE = "results.csv"

#: Columns that change from run to run of the same case (the result file holds the times).
TIMING_COLUMNS = ("wall_time", "compile_time", "result_crc32")

_INPUT_COLUMNS = {
    "case_id": str, "group": str, "design": str, "EI_target": float, "Rd_target": float,
    "Rg_target": float,
    "library_seed": int, "tolerance": float, "rg_reading": str, "particle": int,
    "phase_seed": int,
    "EI": float, "Rd": float, "Rg": float, "setting": int,
}
_MEASURE_COLUMNS = {
    "peak_force": float, "crushing_strength": float, "brazilian_strength": float,
    "displacement_at_peak": float, "strain_at_peak": float, "peak_is_fracture": bool,
    "n_fragments": int, "elastic_energy_at_peak": float, "fractal_dimension_intact": float,
    "fractal_dimension_broken": float, "energy_balance_error": float, "dt": float,
    "steps": int, "n_triangles": int, "wall_time": float, "compile_time": float,
    "stop_reason": str,
}
_TAIL_COLUMNS = {"error": str, "result_file": str, "result_crc32": str}
# columns added since the first tables: an older table lacks them (read as empty)
#: Columns added since the first tables, and the cell an older table's row reads there.
_ADDED_COLUMNS = {"compile_time": "", "result_crc32": "", "rg_reading": "moving_average",
                  "design": ""}
_CHECKSUM = "crc32"
def column_of(key: str) -> str:
    """The column of a solver key: ``solver.<keyword>`` or ``<item>.<field>``."""
    return key if "." in key else f"solver.{key}"


def _key(column: str) -> str | None:
    """The solver key of a column, None for another column."""
    key = column.removeprefix("solver.")
    return key if key in SOLVER_OPTIONS and column_of(key) == column else None


#: The solver columns, in order: the builder's keywords, then the items' fields.
SOLVER_COLUMNS = tuple(column_of(key) for key in SOLVER_OPTIONS)


def table_columns() -> list[str]:
    """Columns of ``results.csv``, in order (see the module docstring)."""
    return [*_INPUT_COLUMNS, *SOLVER_COLUMNS, *_MEASURE_COLUMNS, *_TAIL_COLUMNS, _CHECKSUM]


def _legacy(have: list[str]) -> bool:
    """Whether a header is that of a table before the items (flat solver columns)."""
    return any(c.startswith("solver.") and c.removeprefix("solver.") not in BUILDER
               for c in have)


def _upgraded_column(column: str) -> str:
    """This version's column of a column of a table before the items: a flat
    ``solver.<option>`` is its item's field (:data:`fdem.scene.RENAMED`), a renamed
    keyword's column its new one (:data:`fdem.scene.RENAMED_KEYWORDS`)."""
    flat = column.removeprefix("solver.") if column.startswith("solver.") else None
    if flat in RENAMED_KEYWORDS:
        return f"solver.{RENAMED_KEYWORDS[flat][0]}"
    return ".".join(RENAMED[flat]) if flat in RENAMED else column


#: What a run of a table before the items ran with where the table has no column of an
#: option that did not exist then (:data:`fdem.scene.BEFORE_OPTIONS`), by this version's
#: column; an option missing here had today's default then too.
_BEFORE = {".".join(RENAMED[name]): value for name, value in BEFORE_OPTIONS.items()}


def _upgraded_cells(have: list[str], cells: list[str]) -> dict[str, str]:
    """The cells of a row of a table before the items, by this version's columns
    (:func:`_upgraded_column`; ``solver.stop``, a table, goes to the ``stop.<field>``
    columns)."""
    out = {}
    for column, cell in zip(have, cells, strict=True):
        if column == "solver.stop":
            stop = json.loads(cell) if cell else {}
            out.update({f"stop.{name}": _cell(value) for name, value in stop.items()})
        elif column.removeprefix("solver.") in RENAMED_KEYWORDS:
            # an old value is the value now ("table", the material's kn, a factor of None)
            keyword, now = renamed_keyword(column.removeprefix("solver."), cell)
            out[f"solver.{keyword}"] = cell if now is cell else _cell(now)
        else:
            out[_upgraded_column(column)] = cell
    return out


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool | np.bool_):
        return str(bool(value))
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return repr(float(value))  # shortest string that reads back to the same float
    if isinstance(value, dict | list | tuple):
        return json.dumps(value, sort_keys=True)
    # one row is one line: line breaks in an error message would split it
    return " ".join(str(value).splitlines())


def _encode(cells: list[str]) -> bytes:
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="").writerow(cells)
    body = buffer.getvalue()
    return f"{body},{zlib.crc32(body.encode()):08x}\n".encode()


def _decode(raw: bytes, n_cells: int) -> list[str] | None:
    """The cells of one complete line, or None if it is not a valid row."""
    try:
        text = raw.decode()
    except UnicodeDecodeError:
        return None
    body, comma, checksum = text.rpartition(",")
    if not comma or checksum != f"{zlib.crc32(body.encode()):08x}":
        return None
    cells = next(csv.reader([body]), [])
    return cells if len(cells) == n_cells else None


def _scan(path: Path, older: bool = False) -> tuple[list[list[str]], int, bool]:
    """Valid rows of a table, the byte offset after the last one, and whether an invalid
    last line (cut by a kill) was found after it.

    ``older``: also read a table written before some solver keywords or measures existed
    (its header lacks only ``solver.`` columns, ``compile_time`` or ``result_crc32``);
    solver cells are filled with the keyword's default, which is what those cases ran
    with, the others left empty. Such a table can be read, not resumed.
    """
    columns = table_columns()
    data = path.read_bytes()
    header_end = data.find(b"\n")
    header = data[:header_end].decode(errors="replace") if header_end >= 0 else ""
    have = header.split(",")
    legacy = _legacy(have)
    if legacy:
        named = {_upgraded_column(c) for c in have}
        named |= {f"stop.{f.name}" for f in dataclasses.fields(fdem.Stop)}
    else:
        named = set(have)
    missing = [c for c in columns if c not in named]
    readable = (older and (legacy or not set(have) - set(columns)) and have[-1] == columns[-1]
                and all(c in SOLVER_COLUMNS or c in _ADDED_COLUMNS for c in missing))
    if header != ",".join(columns) and not readable:
        if "case_id" not in have or "crc32" not in have:
            shown = (f"its first line has no case_id and crc32 columns: {header[:60]!r}"
                     if header.isprintable() else "it is a binary file")
            raise fdem.DamagedFileError(f"{path} is not the results table of a sweep "
                                        f"({shown})")
        differ = sorted(set(have) ^ set(columns))
        action = ("it can be read, not resumed: move it away or use another output folder"
                  if readable or not older else "it was written by another version")
        raise fdem.DamagedFileError(
            f"{path}: its header is not that of this version's results table "
            f"(columns differing: {differ[:6]}); {action}")
    fill = {c: _ADDED_COLUMNS[c] if c in _ADDED_COLUMNS else _cell(
        _BEFORE[c] if legacy and c in _BEFORE else SOLVER_DEFAULTS[_key(c)])
        for c in missing}
    order = [have.index(c) if c in have else c for c in columns[:-1]]

    def _decode_row(raw: bytes):
        cells = _decode(raw, len(have) - 1)
        if cells is None or not (missing or legacy):
            return cells
        if legacy:
            # a stop table gives the stop's fields; those it lacks are no limit (None)
            named = _upgraded_cells(have[:-1], cells)
            if "contact.corner_window" not in named and "contact.edge_window" in named:
                # one window for both before the corner window existed
                named["contact.corner_window"] = named["contact.edge_window"]
            stop = any(c.startswith("stop.") for c in named)
            return [named[c] if c in named else "" if stop and c.startswith("stop.")
                    else fill[c] for c in columns[:-1]]
        return [cells[i] if isinstance(i, int) else fill[i] for i in order]

    rows, end, position, cut = [], header_end + 1, header_end + 1, False
    while position < len(data):
        newline = data.find(b"\n", position)
        line_end = len(data) if newline < 0 else newline
        cells = None if newline < 0 else _decode_row(data[position:line_end])
        if cells is None:
            if cut:
                raise fdem.DamagedFileError(
                    f"{path}: invalid line at byte {line_end} after another "
                    "invalid line: the table is damaged, not merely cut")
            cut = True
        elif cut:
            raise fdem.DamagedFileError(
                f"{path}: an invalid line before byte {position} is followed by "
                "valid rows: the table is damaged, not merely cut by a kill")
        else:
            rows.append(cells)
            end = line_end + 1
        position = line_end + 1
    return rows, end, cut


class _Table:
    """``results.csv`` opened for appending, its cut last line (if any) removed, and the
    rows whose result file is missing or fails its CRC-32 dropped (their cases run
    again)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        if not path.exists():
            _write_atomic(path, (",".join(table_columns()) + "\n").encode())
        rows, end, cut = _scan(path)
        if cut:
            log.warning("%s: dropping a cut last line (the sweep was interrupted while "
                        "writing it); its case runs again", path)
            os.truncate(path, end)
        damaged = _damaged_results(path.parent, rows)
        if damaged:
            for case_id, why in damaged.items():
                log.warning("%s: the result file of %s %s; the case runs again", path,
                            case_id, why)
            kept = [cells for cells in rows if cells[0] not in damaged]
            _write_atomic(path, (",".join(table_columns()) + "\n").encode()
                          + b"".join(_encode(cells) for cells in kept))
            rows = kept
        self.damaged = sorted(damaged)
        error = table_columns().index("error")
        self.done = {cells[0] for cells in rows}
        self.failed = sum(1 for cells in rows if cells[error])
        self.fd = os.open(path, os.O_WRONLY | os.O_APPEND)

    def append(self, row: dict) -> None:
        data = _encode([_cell(row.get(column)) for column in table_columns()[:-1]])
        # one write of the whole line, then fsync: a kill leaves at most a cut last line
        written = os.write(self.fd, data)
        while written < len(data):  # a short write (a full disk, a signal): finish it
            written += os.write(self.fd, data[written:])
        os.fsync(self.fd)
        self.done.add(row["case_id"])
        self.failed += bool(row.get("error"))

    def close(self) -> None:
        os.close(self.fd)


def _file_crc32(path: Path) -> str:
    checksum = 0
    with open(path, "rb") as handle:
        while chunk := handle.read(1 << 20):
            checksum = zlib.crc32(chunk, checksum)
    return f"{checksum:08x}"


def _damaged_results(folder: Path, rows: list[list[str]]) -> dict[str, str]:
    """Case id -> what is wrong, for each row whose result file is missing or whose CRC-32
    is not the one its row recorded."""
    columns = table_columns()
    name, crc = columns.index("result_file"), columns.index("result_crc32")
    damaged = {}
    for cells in rows:
        if not cells[name]:
            continue  # a failed case: no file
        path = folder / cells[name]
        if not path.is_file():
            damaged[cells[0]] = f"{cells[name]} is missing"
        elif _file_crc32(path) != cells[crc]:
            damaged[cells[0]] = f"{cells[name]} is damaged (its CRC-32 is not the row's)"
    return damaged


def _fsync_folder(folder: Path) -> None:
    with contextlib.suppress(OSError):  # not possible on every platform
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to a temporary name, sync it, rename it to ``path``."""
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as handle:
        handle.write(data)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)
    _fsync_folder(path.parent)


def _typed(column: str, text: str):
    kind = {**_INPUT_COLUMNS, **_MEASURE_COLUMNS, **_TAIL_COLUMNS}.get(column)
    if kind is float:
        return float(text) if text else math.nan
    if kind is int:
        return int(text) if text else None
    if kind is bool:
        return None if not text else text == "True"
    key = _key(column)
    if kind is str or key is None:
        return text
    kinds = SOLVER_OPTIONS[key]
    if text == "" and "None" in kinds:
        return None
    if text in ("True", "False") and "bool" in kinds:
        return text == "True"
    if text.startswith(("[", "{")):
        return json.loads(text)
    for kind, convert in (("int", int), ("float", float)):
        if kind in kinds:
            with contextlib.suppress(ValueError):
                return convert(text)
    return text


def read_table(path, typed: bool = True) -> list[dict]:
    """The rows of a sweep's ``results.csv`` (or of its folder), sorted by case id.

    A cut last line (a sweep killed while writing it) is dropped with a warning; a missing
    file, another kind of file or an invalid line followed by valid ones raises
    :class:`fdem.DamagedFileError`. A table of an earlier version that lacks solver
    keys added since reads with their defaults, and one written before the items with its
    flat solver columns moved to the items' (:func:`_upgraded_cells`). ``typed``: numbers,
    booleans and the solver settings as Python values (missing floats NaN, missing integers None);
    otherwise the cells as written. The ``crc32`` column is left out.
    """
    path = Path(path)
    if path.is_dir():
        path = path / TABLE
    if not path.is_file():
        raise fdem.DamagedFileError(f"{path} does not exist: expected a sweep's {TABLE} or "
                                    "its folder")
    rows, _, cut = _scan(path, older=True)
    if cut:
        log.warning("%s: dropped a cut last line", path)
    columns = table_columns()[:-1]
    table = [dict(zip(columns, cells, strict=True)) for cells in rows]
    ids = [row["case_id"] for row in table]
    if len(set(ids)) != len(ids):
        twice = sorted({i for i in ids if ids.count(i) > 1})
        raise fdem.DamagedFileError(f"{path}: cases {twice[:5]} have more than one row (two sweeps "
                         "wrote to one folder?)")
    if typed:
        table = [{column: _typed(column, text) for column, text in row.items()}
                 for row in table]
    return sorted(table, key=lambda row: row["case_id"])


def crush_options(row: Mapping) -> dict:
    """Keyword arguments of :func:`fdem.crush` that rerun a row of :func:`read_table`.

    The particle is ``shapes.load_library(<out>/libraries/<group>.npz).contours[particle]``
    (or regenerated from the group's seed).
    """
    return crush_settings({_key(column): value for column, value in row.items()
                           if _key(column) is not None})


