"""The aiding sensors a row may list in `sensors:` (navbench.sensors.aiding's interface), in the
order the simulator's outputs and the logs list them: a sensor of this package is its module, its
config section (navbench.config.SENSOR_SECTIONS) and a line here; one from elsewhere is added by
register()."""

from navbench.config.experiment import add_sensor, remove_sensor
from navbench.sensors.bdfix import BeidouFixAiding
from navbench.sensors.beidou import BeidouAiding
from navbench.sensors.dvl import DvlAiding

AIDING = {sensor.key: sensor for sensor in (BeidouAiding, DvlAiding, BeidouFixAiding)}


def aiding(exp) -> tuple:
    """The aiding sensors of a run, in the order of its `sensors:` list.

    Parameters
    ----------
    exp : navbench.config.Experiment

    Returns
    -------
    tuple of Aiding
    """
    return tuple(AIDING[key].from_config(exp) for key in exp.sensors)


def registered(exp) -> tuple:
    """Every registered aiding sensor of a run config, used or not, in AIDING's order.

    Parameters
    ----------
    exp : navbench.config.Experiment

    Returns
    -------
    tuple of Aiding
    """
    return tuple(sensor.from_config(exp) for sensor in AIDING.values())


def register(sensor, section: str, stream) -> None:
    """Add an aiding sensor class: rows may then list sensor.key in `sensors:`.

    Parameters
    ----------
    sensor : type
        A class of navbench.sensors.aiding's interface.
    section : str
        Its config section.
    stream : type
        A navbench.config.Stream subclass, the section's model.
    """
    add_sensor(sensor.key, section, stream)
    AIDING[sensor.key] = sensor


def unregister(key: str) -> None:
    """Undo register() of the sensor `key`.

    Parameters
    ----------
    key : str
    """
    remove_sensor(key)
    del AIDING[key]
