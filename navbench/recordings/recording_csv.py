"""A recording's CSVs read (docs/recordings.md): a header of unit-named columns, then rows of
numbers; a bad cell, a short row or a non-finite number is one ConfigError line naming the file,
the column and the data row (1 = the first line after the header). JAX-free."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from navbench.config import ConfigError
from navbench.sensors.aiding import Table

FAST_READ_BYTES = 4_000_000  # a larger CSV is parsed by pandas (whose import, 0.3 s, then pays)


def fail(path: Path, column: str, row: int, what: str):
    """Raise the one ConfigError line naming the file, the column and the data row (1: the first after the header)."""
    raise ConfigError(f"{path}: column {column}, row {row}: {what}")


def _fast_numbers(path: Path, n_columns: int) -> np.ndarray | None:
    """The rows of a large CSV below its header by pandas' C parser (8x np.loadtxt, and exact on
    shortest round-trip floats since pandas 3), or None where it is not n_columns finite numbers a
    row (read_csv then finds the bad cell)."""
    import pandas as pd

    try:
        data = pd.read_csv(path, skiprows=1, header=None, dtype=float, engine="c").to_numpy()
    except (ValueError, pd.errors.ParserError, pd.errors.EmptyDataError):
        return None
    return data if data.shape[1] == n_columns and np.isfinite(data).all() else None


def read_csv(path: Path) -> Table:
    """A CSV of unit-named columns as a Table, every cell a finite number."""
    try:
        with path.open(encoding="utf-8") as fh:
            header = fh.readline()
            n_columns = len(header.split(","))
            data = _fast_numbers(path, n_columns) if path.stat().st_size > FAST_READ_BYTES else None
            if data is None:
                data = np.loadtxt(fh, delimiter=",", ndmin=2)
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read ({getattr(exc, 'strerror', None) or exc})") from None
    except ValueError:  # a cell that is not a number, or a row of another length: find it
        data = None
    columns = tuple(c.strip() for c in header.strip().split(","))
    if not header.strip():
        raise ConfigError(f"{path}: empty (no header line of column names)")
    if len(set(columns)) != len(columns):
        raise ConfigError(f"{path}: a column name appears twice in the header: {header.strip()}")
    if data is None or (data.size and data.shape[1] != len(columns)):
        _locate(path, columns)
    data = data.reshape(-1, len(columns))
    bad = ~np.isfinite(data)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        fail(path, columns[col], row + 1, f"{data[row, col]} is not a finite number")
    return Table(columns, data)


def _locate(path: Path, columns: tuple[str, ...]):
    """Raise the ConfigError of the first row that is not len(columns) numbers."""
    for row, line in enumerate(path.read_text(encoding="utf-8").splitlines()[1:], 1):
        cells = line.split(",")
        if len(cells) != len(columns):
            raise ConfigError(f"{path}: row {row}: {len(cells)} values for {len(columns)} columns")
        for name, cell in zip(columns, cells):
            try:
                float(cell)
            except ValueError:
                fail(path, name, row, f"{cell.strip()!r} is not a number")
    raise ConfigError(f"{path}: not a CSV of numbers")
