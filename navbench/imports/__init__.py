"""Importers (docs/recordings.md): logged data in other formats converted into navbench
recordings (navbench.recordings.recording), one module per source format. Pipeline layer: files in, a
recording folder out; no JAX. `write_recording` writes each importer's result whole or not at all."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import yaml

from navbench import store
from navbench.config import ConfigError
from navbench.recordings import recording
from navbench.sensors.aiding import Table


def write_recording(source: Path, out: Path, meta: dict, tables: dict[str, Table]) -> list[Path]:
    """The recording (recording.yaml's content, a Table per <name>.csv) of source written into a
    hidden folder beside out, checked as a replay reads it (recording.read; a refusal names source
    and out), then renamed onto out, so that a failed import leaves nothing. An out that exists
    and is not an empty folder is refused first. Returns the paths written."""
    out = Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ConfigError(f"--out {out}: exists and is not an empty folder (an import writes a new recording)")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = store.temp_sibling(out, "import")
    try:
        tmp.mkdir()
        for name, table in tables.items():
            store.write_csv(tmp / f"{name}.csv", table.columns, table.data)
        store.atomic_write_bytes(tmp / recording.META, yaml.safe_dump(meta, sort_keys=False).encode())
        try:
            recording.read(tmp)
        except ConfigError as exc:
            raise ConfigError(
                f"{source}: its recording is refused: {str(exc).replace(str(tmp.resolve()), str(out))}"
            ) from None
        if out.exists():
            out.rmdir()
        os.rename(tmp, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return [out / f"{name}.csv" for name in tables] + [out / recording.META]
