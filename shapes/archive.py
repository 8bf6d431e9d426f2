"""The archive every file of the packages is: an ``.npz`` of arrays (read without pickle)
with a ``metadata`` entry of UTF-8 JSON bytes naming its ``format`` and ``version``.

The particle library (:func:`shapes.load_library`) and the crushing result
(:func:`fdem.load_result`) are written with :func:`write_archive` and read with
:func:`read_archive`, which checks what every reader needs checked (the file is there,
whole, an archive of the format and of a version read) and names the path and the damage.
"""

from __future__ import annotations

import json
import zipfile
import zlib
from pathlib import Path

import numpy as np

from .errors import DamagedFileError

__all__ = ["read_archive", "write_archive"]


def write_archive(handle_or_path, metadata: dict, arrays: dict, *, compressed: bool = False,
                  sort_keys: bool = False) -> None:
    """Write ``arrays`` and ``metadata`` (JSON, as the uint8 entry ``metadata``) into one
    ``.npz`` archive, deflated if ``compressed``."""
    blob = np.frombuffer(json.dumps(metadata, sort_keys=sort_keys).encode(), dtype=np.uint8)
    save = np.savez_compressed if compressed else np.savez
    if isinstance(handle_or_path, (str, Path)):
        with open(handle_or_path, "wb") as handle:
            save(handle, metadata=blob, **arrays)
    else:
        save(handle_or_path, metadata=blob, **arrays)


def read_archive(path: Path, kind: str, file_format: str, version: int | tuple[int, ...],
                 required: tuple[str, ...]) -> tuple[dict, dict]:
    """The JSON ``metadata`` and the arrays of an ``.npz`` archive of ``file_format``.

    Every array is read in full, so the zip CRC-32 of every entry is checked. Raises
    :class:`DamagedFileError` naming ``path`` for a missing, empty, truncated or corrupted
    file, one of another format (saying which, if it is one of this package's) or of
    another version (``version``: the one version read, or the versions a chain of
    readers reads), and one that lacks an entry of ``required``.
    """
    versions = (version,) if isinstance(version, int) else tuple(version)
    path = Path(path)
    if not path.is_file():
        what = "is a folder" if path.is_dir() else "does not exist"
        raise DamagedFileError(f"{path} {what}: expected a {kind} file (.npz)")
    if path.stat().st_size == 0:
        raise DamagedFileError(f"{path} is empty: expected a {kind} file (.npz)")
    with open(path, "rb") as handle:
        magic = handle.read(6)
    if magic == b"\x93NUMPY":
        raise DamagedFileError(f"{path} is a single .npy array, not a {kind} file (.npz)")
    if not magic.startswith(b"PK\x03\x04"):
        raise DamagedFileError(f"{path} is not a {kind} file: not a zip (.npz) archive")
    try:
        with np.load(path, allow_pickle=False) as data:
            if not hasattr(data, "files"):
                raise DamagedFileError(f"{path} is a single .npy array, not a {kind} file")
            if "metadata" not in data.files:
                raise DamagedFileError(f"{path} is not a {kind} file: it has no metadata "
                                       f"(entries {sorted(data.files)[:6]})")
            meta = json.loads(data["metadata"].tobytes().decode())
            arrays = {name: data[name] for name in data.files if name != "metadata"}
    except DamagedFileError:
        raise
    except (zipfile.BadZipFile, EOFError, OSError, ValueError, zlib.error,
            AttributeError, KeyError) as error:
        # numpy raises ValueError for a file that is neither .npy nor .npz (it would need
        # pickle); json and utf-8 errors are ValueErrors too; a flipped byte in an entry
        # fails its CRC-32 (BadZipFile)
        raise DamagedFileError(f"{path} is truncated, corrupted or not a {kind} file "
                               f"({type(error).__name__}: {error})") from None
    if not isinstance(meta, dict):
        raise DamagedFileError(f"{path} is not a {kind} file: its metadata is not a JSON "
                               "object")
    found = meta.get("format")
    if found != file_format:
        other = {"fdem-particles.library": "a particle library (shapes.load_library)",
                 "fdem-particles.result": "a crushing result (fdem.load_result)"}.get(found)
        what = other or f"format {found!r}"
        raise DamagedFileError(f"{path} is {what}, not a {kind} file ({file_format})")
    found = meta.get("version")
    if found not in versions or isinstance(found, bool):
        newer = isinstance(found, int) and found > max(versions)
        hint = (": it was written by a newer version of this package; upgrade to read it"
                if newer else "")
        read = " and ".join(map(str, versions))
        raise DamagedFileError(f"{path}: {kind} format version {found!r}; this package "
                               f"reads version {read}{hint}")
    missing = sorted(set(required) - set(arrays))
    if missing:
        raise DamagedFileError(f"{path}: the {kind} lacks the entries {missing}")
    return meta, arrays
