"""What every config section shares: strict pydantic models and one-line errors."""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, model_serializer

from navbench.physics.earth import MAX_ABS_LAT_DEG  # noqa: F401 (the bounds' one place, used by the sections)

PositiveFloat = Annotated[float, Field(gt=0)]
NonNegFloat = Annotated[float, Field(ge=0)]
Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]
NonNegVec3 = Annotated[list[NonNegFloat], Field(min_length=3, max_length=3)]
Window = Annotated[list[float], Field(min_length=2, max_length=2)]

DEG = 3.141592653589793 / 180.0  # rad per deg, the one conversion factor of the config boundary

# What a marine surface vehicle can be (docs/pipeline.md, "Physical bounds"): beyond these a config
# is refused in one line rather than run into a numerical failure of the truth or the filters.
MAX_ACCEL_MPS2 = 10.0  # about 1 g, per axis of a Table 1 segment
MAX_SPEED_MPS = 300.0  # horizontal speed of the truth (the paper's ship: 17.7 m/s at most)
MAX_TRAJECTORY_S = 1.0e6  # the last segment's end: the truth is integrated on a 1 s grid to it
Angle = Annotated[float, Field(ge=-360.0, le=360.0)]  # a mean, phase, longitude or orbital angle (deg)


class ConfigError(ValueError):
    """A config problem, phrased as one line: 'FILE: KEY: what is wrong' (any line breaks in
    the message, e.g. from a quoted value, are folded into spaces)."""

    def __init__(self, msg: str):
        super().__init__(" ".join(str(msg).split()))


class KeyedError(ValueError):
    """A cross-field problem raised by a model validator, with the key path (relative to
    the model that raised it) that the message should name."""

    def __init__(self, key: str, msg: str):
        super().__init__(msg)
        self.key, self.msg = key, msg


class Section(BaseModel):
    """Base of every config section: unknown keys, type coercion from strings and non-finite
    numbers (inf, nan) in any float field are refused."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, allow_inf_nan=False)

    def _unused(self, key: str, value) -> bool:
        """Whether key, one added after runs were made, is at its no-effect value (a section
        overrides this): a dump (config.yaml, the run's identity) leaves it out, so that runs
        made before it keep their identity."""
        return False

    @model_serializer(mode="wrap")
    def _without_unused_keys(self, handler):
        return {k: v for k, v in handler(self).items() if not self._unused(k, v)}
