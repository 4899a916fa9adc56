"""Files of a run folder, each written atomically (temporary name in the same folder, then rename)."""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import tempfile
from pathlib import Path

import numpy as np


_UMASK = os.umask(0)
os.umask(_UMASK)


@contextlib.contextmanager
def atomic_path(path: Path):
    """A temporary path beside `path` for the block to write; fsynced and renamed onto `path`
    when the block ends, removed if it raises: readers see the old file or the whole new one."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.fchmod(fd, 0o666 & ~_UMASK)  # mkstemp makes 0600; a run's files are as readable as any
    os.close(fd)
    try:
        yield Path(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write data to path atomically (see atomic_path)."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def write_csv(path: Path, columns, data: np.ndarray) -> None:
    """A CSV with a header row of unit-named columns, full float64 precision."""
    buf = io.StringIO()
    np.savetxt(buf, data, delimiter=",", header=",".join(columns), comments="", fmt="%.17g")
    atomic_write_bytes(path, buf.getvalue().encode())


def write_json(path: Path, obj) -> None:
    atomic_write_bytes(path, (json.dumps(obj, indent=2, sort_keys=False) + "\n").encode())


def write_npz(path: Path, arrays: dict) -> None:
    """A NumPy .npz archive of named arrays (docs/series.md), written atomically."""
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    atomic_write_bytes(path, buf.getvalue())


def read_series(path: Path) -> dict:
    with np.load(path) as data:
        return {k: data[k] for k in data.files}


def slug(text: str) -> str:
    """A file-name-safe form of a row name: 'SINS/BD/DVL' -> 'sins-bd-dvl'."""
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-") or "run"
