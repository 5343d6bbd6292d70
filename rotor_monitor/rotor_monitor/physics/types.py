"""Value objects passed between the physics modules, the engine and the edges.

All quantities in SI units: N/m, N s/m, rad/s, rad. Arrays held here are made read-only
so that a result, once built, cannot change under its readers.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np


def value_of(cls: type, **fields: object) -> object:
    """An instance of the frozen dataclass ``cls`` from all of its fields, given in field order.

    The same object as ``cls(**fields)`` gives (equal, and pickled to the same bytes) without the
    generated frozen ``__init__``, which sets every field through object.__setattr__: about three
    times faster, for the value objects built at every speed sample (modes, bearing coefficients,
    monitoring states). A slotted one (``slots=True``) is made through its :func:`builder`.
    """
    make = _BUILDERS.get(cls) or ("__slots__" in cls.__dict__ and builder(cls))
    if not make:
        obj = object.__new__(cls)
        obj.__dict__.update(fields)
        return obj
    obj = make()
    for name, value in fields.items():
        setattr(obj, name, value)
    obj.__class__ = cls
    return obj


_BUILDERS: dict[type, type] = {}


def builder(cls: type) -> type:
    """A plain class with the slots of the frozen slotted dataclass ``cls``, to build a ``cls`` fast:
    make one, set every field as an attribute, then ``obj.__class__ = cls`` (the same layout, so
    CPython allows it; from then on the object is a frozen ``cls`` like any other). About half the
    cost of a ``__dict__``-based value object, freeing included (no dict): the hot path builds
    fifteen of them per speed sample."""
    made = _BUILDERS.get(cls)
    if made is None:
        made = _BUILDERS[cls] = type(f"_{cls.__name__}Fields", (), {"__slots__": cls.__slots__})
    return made


def frozen_array(values: object, dtype: type = float) -> np.ndarray:
    """Return a read-only copy of ``values`` as a numpy array."""
    array = np.array(values, dtype=dtype)
    array.setflags(write=False)
    return array


class Whirl(str, Enum):
    """Sense of the orbit of a mode relative to the spin (+x towards +y)."""

    FORWARD = "forward"
    BACKWARD = "backward"
    MIXED = "mixed"  # some nodes whirl forward, others backward
    DEGENERATE = "degenerate"  # repeated root (isotropic support at rest): sense is not defined
    REAL = "real"  # overdamped real root: no whirl at all
    PLANAR = "planar"  # straight-line orbit at every node (e.g. anisotropic support at rest)


@dataclass(frozen=True, slots=True)
class BearingCoefficients:
    """Linearised bearing at one speed: film force on the journal f = -K q - C q_dot.

    ``static_load_n`` is the static load the bearing carries (force of the journal on the
    bearing, x and y, N): gravity share plus any extra static load. Eccentricity ratio and
    attitude angle are NaN for models without a film (linear, table).
    """

    node: int
    model: str
    speed_rad_s: float
    static_load_n: np.ndarray  # (2,)
    eccentricity_ratio: float
    attitude_angle_rad: float
    stiffness_n_m: np.ndarray  # (2, 2) [[kxx, kxy], [kyx, kyy]]
    damping_n_s_m: np.ndarray  # (2, 2) [[cxx, cxy], [cyx, cyy]]

    def as_dict(self) -> dict[str, float | int | str]:
        """Flat dict with the keys of the ``bearings`` command's JSON output."""
        k, c = self.stiffness_n_m, self.damping_n_s_m
        return {
            "node": self.node,
            "model": self.model,
            "speed_rad_s": float(self.speed_rad_s),
            "eccentricity_ratio": float(self.eccentricity_ratio),
            "attitude_angle_rad": float(self.attitude_angle_rad),
            "kxx": float(k[0, 0]),
            "kxy": float(k[0, 1]),
            "kyx": float(k[1, 0]),
            "kyy": float(k[1, 1]),
            "cxx": float(c[0, 0]),
            "cxy": float(c[0, 1]),
            "cyx": float(c[1, 0]),
            "cyy": float(c[1, 1]),
            "static_load_n": float(np.hypot(*self.static_load_n)),
        }


@dataclass(frozen=True, slots=True)
class Mode:
    """One eigenvalue of the state matrix, read as a whirl mode.

    ``eigenvalue`` is lambda = -zeta*omega_n + i*omega_d in rad/s. For a complex pair only the
    root with positive imaginary part is kept as a Mode. ``index`` points into
    ``ModalSolution.eigenvalues`` / the columns of ``ModalSolution.eigenvectors``.
    ``branch`` is -1 until mode tracking assigns one.
    """

    index: int
    eigenvalue: complex
    frequency_rad_s: float  # damped natural frequency |Im(lambda)|
    damping_ratio: float  # -Re(lambda) / |lambda|
    log_decrement: float  # -2 pi Re(lambda) / |Im(lambda)|; inf for a real root
    whirl: Whirl
    branch: int = -1

    @property
    def frequency_hz(self) -> float:
        return self.frequency_rad_s / (2.0 * np.pi)

    @property
    def stable(self) -> bool:
        return self.eigenvalue.real < 0.0


@dataclass(frozen=True)
class ModalSolution:
    """Every eigenvalue and eigenvector of the rotor's state matrix at one spin speed."""

    speed_rad_s: float
    eigenvalues: np.ndarray  # (2n,) complex, rad/s
    eigenvectors: np.ndarray  # (2n, 2n) complex, columns; first n rows are displacements
    modes: tuple[Mode, ...]  # oscillating modes (Im > 0), sorted by frequency
    overdamped: tuple[Mode, ...]  # real roots, kept apart
    bearings: tuple[BearingCoefficients, ...]

    def shape(self, mode: Mode) -> np.ndarray:
        """Displacement part of a mode's eigenvector (n complex entries)."""
        n = self.eigenvectors.shape[0] // 2
        return self.eigenvectors[:n, mode.index]


@dataclass(frozen=True)
class Branch:
    """One tracked mode branch of a Campbell diagram: values per grid speed (NaN where absent)."""

    id: int
    whirl: Whirl  # dominant whirl over the range
    frequency_rad_s: np.ndarray
    damping_ratio: np.ndarray
    log_decrement: np.ndarray
    real_part: np.ndarray  # Re(lambda), 1/s
    whirl_per_speed: tuple[Whirl, ...] = field(default=())


@dataclass(frozen=True)
class CriticalSpeed:
    """A speed where a branch's whirl frequency equals ``order`` times the spin speed."""

    speed_rad_s: float
    order: float
    branch: int
    whirl: Whirl
    frequency_rad_s: float
    damping_ratio: float
    log_decrement: float
    amplification_factor: float  # 1 / (2 zeta); inf when zeta <= 0

    def as_dict(self) -> dict[str, float | int | str]:
        return {
            "speed_rad_s": float(self.speed_rad_s),
            "order": float(self.order),
            "branch": int(self.branch),
            "whirl": self.whirl.value,
            "frequency_rad_s": float(self.frequency_rad_s),
            "damping_ratio": float(self.damping_ratio),
            "log_decrement": float(self.log_decrement),
            "amplification_factor": float(self.amplification_factor),
        }
