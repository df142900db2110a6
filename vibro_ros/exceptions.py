"""The errors vibro_ros raises. Every message names what was wrong and the value."""


class VibroError(Exception):
    """Base class of every vibro_ros error."""


class ConfigError(VibroError, ValueError):
    """A parameter file or parameter value is invalid (names the parameter and value)."""


class WellPosednessError(ConfigError):
    """The configuration has no stable rest state or an undefined mode (names the cause)."""


class SimulationError(VibroError, RuntimeError):
    """The hybrid simulation reached a state its model does not define."""


class RecordingError(VibroError, OSError):
    """A log could not be written or read (names the path and the cause)."""
