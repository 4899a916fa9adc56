"""Files of a run folder: each written atomically (temporary name in the same folder, then
rename); a whole run claimed atomically (written into a hidden sibling folder, renamed into
place); a complete run's metrics.json lists the size and BLAKE2b checksum of every file, which
verify_run checks (docs/pipeline.md, completion and verification).
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import re
import shutil
from pathlib import Path

import numpy as np


def temp_sibling(path: Path, tag: str = "") -> Path:
    """A hidden name beside `path`, .<name>.<pid>-<tag><hex>.tmp: unique to this process, and
    removable by remove_stale once the process is gone."""
    return path.parent / f".{path.name}.{os.getpid()}-{tag}{os.urandom(4).hex()}.tmp"


@contextlib.contextmanager
def atomic_path(path: Path):
    """A temporary path beside `path` (temp_sibling) for the block to write; fsynced and renamed
    onto `path` when the block ends, removed if it raises: readers see the old file or the whole
    new one, and what a killed process leaves is removed by the next batch (remove_stale)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temp_sibling(path)
    os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))  # mode 0666 less the umask
    try:
        yield tmp
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write data to path atomically (see atomic_path); an OSError is a StoreError naming the path."""
    try:
        with atomic_path(path) as tmp:
            tmp.write_bytes(data)
    except StoreError:
        raise
    except OSError as exc:
        _raise_store_error(exc, path)


def write_csv(path: Path, columns, data: np.ndarray) -> None:
    """A CSV with a header row of unit-named columns; each float as its shortest repr that
    reads back to the same float64 (0.1, not 0.10000000000000001)."""
    rows = np.asarray(data, dtype=float).tolist()
    text = "\n".join([",".join(columns), *(",".join(map(repr, r)) for r in rows)]) + "\n"
    atomic_write_bytes(path, text.encode())


def write_json(path: Path, obj) -> None:
    atomic_write_bytes(path, (json.dumps(obj, indent=2, sort_keys=False) + "\n").encode())


def npz_bytes(arrays: dict) -> bytes:
    """A compressed NumPy .npz archive of named arrays (docs/series.md)."""
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return buf.getvalue()


MARKER = "metrics.json"  # written last: the run's completion marker, listing every other file
ERROR = "error.txt"
PENDING = ".metrics.json.pending"  # the marker's name until its run folder is in place
REQUIRED = ("experiment", "run_index", "metrics", "files")  # keys every complete run's marker has


class DamagedRun(ValueError):
    """A run folder whose metrics.json is unreadable or does not match its files; one line."""


class StoreError(OSError):
    """A run folder that cannot be written (permission, disk full); the message names the path."""


def checksum(data: bytes) -> str:
    return hashlib.blake2b(data, digest_size=16).hexdigest()


def file_entries(files: dict[str, bytes]) -> dict:
    """{name: {size_bytes, blake2b}} of a run's files (metrics.json's "files")."""
    return {name: {"size_bytes": len(data), "blake2b": checksum(data)} for name, data in sorted(files.items())}


def verify_run(folder: Path, checksums: bool = False, unlisted_ok: bool = False) -> str | None:
    """None when the folder holds no metrics.json (incomplete) or a verified one; else what is
    wrong, one line. Sizes are always checked, the BLAKE2b checksums when `checksums`.
    unlisted_ok: a run's marker without "files" (made before checksums) passes (table, plot)."""
    folder = Path(folder)
    marker = folder / MARKER
    try:
        text = marker.read_text(encoding="utf-8")
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError) as exc:
        return f"{marker}: unreadable ({getattr(exc, 'strerror', None) or exc})"
    try:
        m = json.loads(text)
    except ValueError:
        return f"{marker}: {'empty' if not text.strip() else 'truncated or not JSON'}"
    if unlisted_ok and isinstance(m, dict) and "files" not in m and all(k in m for k in REQUIRED if k != "files"):
        return None
    if not isinstance(m, dict) or any(k not in m for k in REQUIRED) or not isinstance(m["files"], dict):
        missing = [k for k in REQUIRED if not isinstance(m, dict) or k not in m]
        return f"{marker}: not a navbench run's metrics.json (missing {', '.join(missing) or 'files'})"
    for name, entry in m["files"].items():
        path = folder / name
        try:
            size = path.stat().st_size
        except OSError:
            return f"{path}: missing (listed in metrics.json)"
        if not isinstance(entry, dict) or size != entry.get("size_bytes"):
            listed = entry.get("size_bytes") if isinstance(entry, dict) else entry
            return f"{path}: {size} bytes, metrics.json says {listed}"
        if checksums and checksum(path.read_bytes()) != entry.get("blake2b"):
            return f"{path}: BLAKE2b checksum differs from metrics.json (damaged)"
    return None


def run_folders(parent: Path, depth: int = 1) -> list[Path]:
    """The folders holding metrics.json `depth` levels below `parent` (1: an experiment folder's
    runs, 2: a runs root's), sorted; hidden temporaries (temp_sibling) included."""
    return sorted(p.parent for p in Path(parent).glob("*/" * depth + MARKER))


def find_runs(root: Path) -> list[Path]:
    """The run folders (holding metrics.json) at root or at any depth below it, sorted: a runs
    root, an experiment folder or one run."""
    root = Path(root)
    return [root] if (root / MARKER).is_file() else sorted(p.parent for p in root.rglob(MARKER))


def check_run(folder: Path, checksums: bool = False) -> None:
    """Raise DamagedRun naming the file when verify_run finds the folder damaged (a marker
    without a file list passes: see verify_run)."""
    problem = verify_run(folder, checksums, unlisted_ok=True)
    if problem:
        raise DamagedRun(problem)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale(parent: Path) -> None:
    """The hidden temporaries (temp_sibling: run folders, files, results tables) in an experiment
    folder that were left by a process no longer running (a killed driver)."""
    for tmp in Path(parent).glob(".*.tmp"):
        pid = tmp.name[1:-4].rsplit(".", 1)[-1].split("-")[0]
        if pid.isdigit() and _alive(int(pid)):
            continue
        if tmp.is_dir():
            shutil.rmtree(tmp, ignore_errors=True)
        else:
            tmp.unlink(missing_ok=True)


def remove_folder(folder: Path) -> None:
    """Remove a run folder, if there, as readers expect: renamed to a hidden temporary first
    (temp_sibling; gone at once for a reader, and removed by the next batch if this process dies),
    then deleted. A file hard-linked into another run (a reused run's) lives on there."""
    folder = Path(folder)
    if folder.exists():
        gone = temp_sibling(folder, "old")
        os.rename(folder, gone)
        shutil.rmtree(gone, ignore_errors=True)


def _raise_store_error(exc: OSError, path) -> None:
    err = StoreError(f"cannot write {getattr(exc, 'filename', None) or path}: {exc.strerror or exc}")
    err.errno = exc.errno
    raise err from None


def link_or_copy(src: Path, dst: Path) -> None:
    """dst as a hard link to src (no extra disk), or a copy where the file system refuses the
    link (another file system, too many links)."""
    try:
        os.link(src, dst)
    except OSError:
        shutil.copyfile(src, dst)


def write_run(folder: Path, files: dict[str, bytes | Path], marker: dict, is_complete) -> bool:
    """Write a run's files, then its marker (+ "files": each file's size and BLAKE2b), into a
    hidden sibling folder, rename it into place and then the marker to metrics.json: claimed
    atomically, never complete before every file is whole. A file given as a Path is hard-linked
    (link_or_copy) and listed as what the link holds. An incomplete or damaged folder there is
    replaced; a complete one (is_complete(folder), e.g. written meanwhile by another driver) is
    kept and False returned. OSError: StoreError."""
    folder = Path(folder)
    tmp = temp_sibling(folder)
    try:
        tmp.mkdir(parents=True)
        for name, data in files.items():
            if isinstance(data, Path):
                link_or_copy(data, tmp / name)
            else:
                (tmp / name).write_bytes(data)
        m = dict(
            marker,
            files=file_entries(
                {name: (tmp / name).read_bytes() if isinstance(data, Path) else data for name, data in files.items()}
            ),
        )
        pending = tmp / PENDING  # not named metrics.json until the folder is in place (globs see hidden folders)
        pending.write_text(json.dumps(m, indent=2) + "\n", encoding="utf-8")
        for path in tmp.iterdir():
            with open(path, "rb") as fh:
                os.fsync(fh.fileno())
        if folder.exists():
            if is_complete(folder):
                shutil.rmtree(tmp)
                return False
            remove_folder(folder)
        try:
            os.rename(tmp, folder)
            os.rename(folder / PENDING, folder / MARKER)
        except OSError:  # another driver claimed the folder between our check and our renames
            shutil.rmtree(tmp, ignore_errors=True)
            if folder.exists() and is_complete(folder):
                return False
            raise
        return True
    except BaseException as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        if isinstance(exc, OSError) and not isinstance(exc, StoreError):
            _raise_store_error(exc, folder)
        raise


def write_error(folder: Path, text: str) -> None:
    """error.txt of a failed run (a folder without metrics.json: incomplete)."""
    try:
        if (Path(folder) / MARKER).exists():
            return  # a complete run stays complete
        atomic_write_bytes(Path(folder) / ERROR, text.encode())
    except OSError as exc:
        _raise_store_error(exc, Path(folder) / ERROR)


def read_npz(path: Path) -> dict:
    """Every named array of an .npz file (a run's series.npz whole; report.results.read_series reads some)."""
    with np.load(path) as data:
        return {k: data[k] for k in data.files}


def slug(text: str) -> str:
    """A file-name-safe form of a row name: 'SINS/BD/DVL' -> 'sins-bd-dvl'."""
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-") or "run"
