"""The batch keys of an experiment file as strict sections: `rows` (checked one by one when the
file is expanded, navbench.pipeline.batch_file), `sweep` (grid crossed with zip), `monte_carlo` and
`paper`, with a row's own keys and the most runs one file may expand to."""

from __future__ import annotations

import itertools
import json
from typing import Annotated, Any, Optional

from pydantic import Field, model_validator

from navbench.config import Section
from navbench.config.base import KeyedError

BATCH_KEYS = ("rows", "sweep", "monte_carlo", "paper")
ROW_KEYS = ("name", "paper_max_error_m")  # a row's own keys; the rest are run keys
MAX_RUNS = 1_000_000  # runs one batch file may expand to, checked before any run is planned


class Sweep(Section):
    """Sweep points over any key paths: `grid` (cartesian product of its lists) crossed with
    `zip` (lists of one length, taken together). Each point's values override the row's."""

    grid: dict[str, Annotated[list[Any], Field(min_length=1)]] = {}
    zip: dict[str, Annotated[list[Any], Field(min_length=1)]] = {}

    @model_validator(mode="after")
    def _keys(self):
        for part in ("grid", "zip"):
            for key in getattr(self, part):
                if key.split(".")[0] in ("name", "row") + BATCH_KEYS or not all(key.split(".")):
                    raise KeyedError(f"{part}.{key}", "cannot be swept (not a config key path of a run)")
        for key, values in self.grid.items():  # a value twice would be two points of one run folder
            texts = [json.dumps(v, sort_keys=True, default=str) for v in values]
            if len(set(texts)) < len(texts):
                raise KeyedError(f"grid.{key}", f"lists {next(t for t in texts if texts.count(t) > 1)} twice")
        both = set(self.grid) & set(self.zip)
        if both:
            raise KeyedError(f"grid.{sorted(both)[0]}", "is also in zip (a key is swept by grid or zip)")
        lengths = {key: len(v) for key, v in self.zip.items()}
        if len(set(lengths.values())) > 1:
            raise KeyedError("zip", f"lists must have one length, got {lengths}")
        return self

    def size(self) -> int:
        """The number of points, without making them (checked against MAX_RUNS first)."""
        n = len(next(iter(self.zip.values()))) if self.zip else 1
        for values in self.grid.values():
            n *= len(values)
        return n

    def points(self) -> list[dict[str, Any]]:
        """Every point, an ordered mapping key path -> value: each zip position crossed with
        every grid combination (zip outermost, grid keys in file order)."""
        zipped = [dict(zip(self.zip, values)) for values in zip(*self.zip.values())] if self.zip else [{}]
        grid = [dict(zip(self.grid, values)) for values in itertools.product(*self.grid.values())]
        return [{**z, **g} for z in zipped for g in grid]


class PaperErrors(Section):
    """One line of the paper's table: its maximal north, east and position errors (m)."""

    north: float
    east: float
    position: float


class Paper(Section):
    """Where the paper printed what a batch reproduces: 'Table 2', 'Figure 5', and a note."""

    table: str = ""
    figure: str = ""
    note: str = ""


class Batch(Section):
    """The batch keys of an experiment file (rows are checked one by one in batch_file.expand)."""

    rows: list[Any] = []
    sweep: Optional[Sweep] = None
    monte_carlo: Annotated[int, Field(ge=1, le=MAX_RUNS)] = 1
    paper: Optional[Paper] = None
