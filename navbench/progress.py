"""The command line's progress bar for `navbench run` (the library reports to
navbench.executors.NoProgress; only navbench.cli imports this)."""

from __future__ import annotations

from navbench.executors import NoProgress


class RichProgress(NoProgress):
    """A rich progress bar on stderr: runs done, failed, running, elapsed time and ETA."""

    def __init__(self):
        from rich.console import Console
        from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                                   TimeRemainingColumn)

        self.console = Console(stderr=True)
        self.bar = Progress(TextColumn("[bold]runs"), BarColumn(), MofNCompleteColumn(),
                            TextColumn("done [green]{task.fields[done]}[/] failed [red]{task.fields[failed]}[/] "
                                       "running [cyan]{task.fields[running]}[/]"),
                            TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                            console=self.console, transient=False)
        self.task = None

    def start(self, total, note=""):
        if note:
            self.console.print(note)
        self.bar.start()
        self.task = self.bar.add_task("runs", total=total, done=0, failed=0, running=0)

    def update(self, done, failed, running):
        self.bar.update(self.task, completed=done + failed, done=done, failed=failed, running=running)

    def message(self, text):
        self.console.print(text)

    def stop(self):
        self.bar.stop()
