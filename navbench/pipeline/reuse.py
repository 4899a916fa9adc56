"""The complete runs a batch keeps instead of running again (issue 23 item 1): a complete run
of another config in a task's folder set aside as <run-id>@<config key> and one of the task's own
config brought back (make_way), an identical run elsewhere under the runs root copied
(completed_index, copy_run), and what `navbench run` would do with each task (plan_status:
--plan)."""

from __future__ import annotations

import json
import os
from pathlib import Path

from navbench import store
from navbench.pipeline.runs import Task, config_key, folder_complete, is_complete, run_config

ASIDE = "@"  # <run-id>@<config key>: a complete run of a config that is not the current one


def aside(folder: Path, key: str) -> Path:
    """Where a complete run of config `key` is kept while another config's run has its folder."""
    return folder.with_name(f"{folder.name}{ASIDE}{key}")


def _kept_key(folder: Path) -> str | None:
    """The config key of a complete (size-verified) run folder (one made before metrics.json had
    it: a hash of its config.yaml); None when the folder holds no complete run."""
    try:
        if not (folder / store.MARKER).is_file() or store.verify_run(folder) is not None:
            return None
        return (
            json.loads((folder / store.MARKER).read_text()).get("config_key")
            or store.checksum((folder / "config.yaml").read_bytes())[:16]
        )
    except (OSError, ValueError, AttributeError):
        return None


def make_way(task: Task) -> None:
    """Keep every config's results (issue 23 item 1): a complete run of another config in the
    task's folder is renamed <run-id>@<its config key> (an edited config never replaces a
    result), and a complete run of the task's own config kept so earlier is renamed back into
    place, over what holds no result there (so editing a config back redoes nothing, even after
    a failed run of the edit). Renames only; OSError: StoreError."""
    folder = task.folder
    try:
        if folder_complete(folder, task.exp):
            return
        key = _kept_key(folder)
        if key is not None:
            kept = aside(folder, key)
            if _kept_key(kept) == key:  # that config's run is kept already (the same numbers)
                store.remove_folder(folder)
            else:
                store.remove_folder(kept)
                os.rename(folder, kept)
        earlier = aside(folder, config_key(task.exp))
        if folder_complete(earlier, task.exp):
            store.remove_folder(folder)  # a failed, incomplete or damaged run: no result to keep
            os.rename(earlier, folder)
    except OSError as exc:
        raise store.StoreError(f"cannot set aside or restore {folder}: {exc.strerror or exc}") from None


def plan_status(tasks: list[Task], reuse: bool = True) -> list[str]:
    """What `navbench run` would do with each task, read off the store (sizes, not checksums)
    without changing it: 'done' (complete in its folder), 'kept' (complete as <run-id>@<config
    key>: renamed back, not run; make_way), 'copy' (an identical run elsewhere under the runs
    root: copied, not run; with reuse) or 'run'."""
    index = completed_index({t.folder.parent.parent for t in tasks}) if reuse else {}
    return [
        "done"
        if is_complete(t)
        else "kept"
        if folder_complete(aside(t.folder, config_key(t.exp)), t.exp)
        else "copy"
        if (config_key(t.exp), t.run_index) in index
        else "run"
        for t in tasks
    ]


def completed_index(roots) -> dict[tuple[str, int], Path]:
    """(config_key, run_index) -> folder of every complete (size-verified) run under the given
    runs roots, not itself a copy."""
    index = {}
    for root in roots:
        for folder in store.run_folders(root, depth=2):
            if store.verify_run(folder) is not None:
                continue
            try:
                m = json.loads((folder / store.MARKER).read_text())
            except (OSError, ValueError):
                continue
            if "config_key" in m and not m.get("reused_from"):
                index.setdefault((m["config_key"], m["run_index"]), folder)
    return index


def copy_run(src: Path, task: Task) -> bool:
    """Complete task's folder from an identical run in src (same config but for the names),
    checksum-verified first; False (nothing written) when src does not verify. The files but
    config.yaml (and the marker) are hard links to src's (store.link_or_copy): no extra disk."""
    if store.verify_run(src, checksums=True) is not None:
        return False
    m = json.loads((Path(src) / store.MARKER).read_text())
    files = {name: Path(src) / name for name in m["files"] if name != "config.yaml"}
    files["config.yaml"] = run_config(task.exp).encode()
    m.pop("files")
    m.update(
        experiment=task.exp.name,
        row=task.exp.row,
        run_id=task.folder.name,
        point=task.point,
        reused_from=os.path.relpath(src, task.folder.parent.parent),
    )
    store.write_run(task.folder, files, m, lambda folder: folder_complete(folder, task.exp, checksums=True))
    return True
