"""Exceptions shared by the physics, the engine and the edges."""


class RotorMonitorError(Exception):
    """Base class of every error this package raises on purpose."""


class ConfigError(RotorMonitorError, ValueError):
    """A configuration file or parameter is invalid; the message names the key path."""

    def __init__(self, path: str, value: object, expected: str, source: str = "") -> None:
        self.path = path
        self.value = value
        self.expected = expected
        self.source = source
        where = f"{source}: " if source else ""
        shown = repr(value)
        if len(shown) > 80:
            shown = shown[:77] + "..."
        super().__init__(f"{where}{path} = {shown}: expected {expected}")


class ModelNotApplicable(RotorMonitorError):
    """The physical model does not hold at this operating point.

    Raised, for example, when a fluid-film bearing cannot carry its static load below the
    configured maximum eccentricity ratio (standstill, slow roll). Not a failure of the program:
    the monitor reports such points as outside the model's range.
    """
