"""The command line's progress bar for `navbench run` (the library reports to
navbench.pipeline.executors.NoProgress; only navbench.cli.batch_commands imports this)."""

from __future__ import annotations

import time

from navbench.pipeline.executors import NoProgress


def eta_text(elapsed_s: float, finished: int, total: int) -> str:
    """The time left at the mean pace of this batch's finished runs ('-:--:--' before the first
    finishes), so that an interrupted or resumed batch's ETA counts every run still to do."""
    if finished <= 0 or total <= finished:
        return "-:--:--" if finished < total else "0:00:00"
    left = int(round(elapsed_s / finished * (total - finished)))
    return f"{left // 3600}:{left // 60 % 60:02d}:{left % 60:02d}"


def counts_text(done: int, failed: int, running: int, total: int) -> str:
    """'runs 4/10 finished: 3 ok, 1 failed; 2 running' (finished = ok + failed)."""
    return f"runs {done + failed}/{total} finished: {done} ok, {failed} failed; {running} running"


class RichProgress(NoProgress):
    """A rich progress bar on stderr: runs finished of those to do (ok, failed), running, the
    elapsed time and the ETA at this batch's pace; "nothing to do" for a complete rerun."""

    def __init__(self):
        from rich.console import Console
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

        self.console = Console(stderr=True)
        self.bar = Progress(
            TextColumn("{task.fields[counts]}"),
            BarColumn(),
            TimeElapsedColumn(),
            TextColumn("ETA {task.fields[eta]}"),
            console=self.console,
            transient=False,
        )
        self.task, self.total, self.t0 = None, 0, 0.0

    def start(self, total, note=""):
        if note:
            self.console.print(note)
        self.total, self.t0 = total, time.monotonic()
        if total == 0:
            return
        self.bar.start()
        self.task = self.bar.add_task("runs", total=total, counts=counts_text(0, 0, 0, total), eta="-:--:--")

    def update(self, done, failed, running):
        if self.task is None:
            return
        self.bar.update(
            self.task,
            completed=done + failed,
            counts=counts_text(done, failed, running, self.total),
            eta=eta_text(time.monotonic() - self.t0, done + failed, self.total),
        )

    def message(self, text):
        self.console.print(text)

    def stop(self):
        if self.task is not None:
            self.bar.stop()
