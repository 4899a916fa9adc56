"""The aiding sensors a row may list in `sensors:` (navbench.sensors.aiding's interface): a new
sensor is its module, its config section (navbench.config.SENSOR_SECTIONS) and a line here."""

from navbench.sensors.bdfix import BeidouFixAiding
from navbench.sensors.beidou import BeidouAiding
from navbench.sensors.dvl import DvlAiding

AIDING = {sensor.key: sensor for sensor in (BeidouAiding, DvlAiding, BeidouFixAiding)}


def aiding(exp) -> tuple:
    """The aiding sensors of a run, in the order of its `sensors:` list."""
    return tuple(AIDING[key].from_config(exp) for key in exp.sensors)
