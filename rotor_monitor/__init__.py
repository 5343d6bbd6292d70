"""rotor_monitor: online rotor condition monitoring for multi-stage centrifugal pumps."""

__version__ = "0.1.0"
