"""The per-sample value objects built fast (physics.types.builder) are the frozen dataclasses their
constructors make: the same type, equal, pickled to the same bytes, frozen, without a __dict__."""

from __future__ import annotations

import dataclasses
import pickle

import pytest

from rotor_monitor.config import load_config
from rotor_monitor.engine.engine import MonitorEngine
from rotor_monitor.engine.state import CaseState, CriticalProximity, ElementOrbit, ModeView, MonitorState
from rotor_monitor.physics.types import BearingCoefficients, Mode, Whirl, builder, value_of


def _objects(state: MonitorState) -> list[object]:
    """The state and every value object it holds that the hot path builds."""
    case = state.cases[0]
    out: list[object] = [state, case, *state.bearings, *case.orbits]
    for view in state.nearest_modes:
        out += [view, view.mode]
    out += [p for p in (case.critical_below, case.critical_above) if p is not None]
    return out


def test_the_hot_path_s_objects_are_those_of_their_constructors(default_config_path) -> None:
    engine = MonitorEngine(load_config(default_config_path))
    engine.process(1_000_000_000, 200.0)
    state = engine.process(1_001_000_000, 200.05)  # from the speed window: every object built fast
    objects = _objects(state)
    kinds = {type(o) for o in objects}
    assert kinds == {MonitorState, CaseState, BearingCoefficients, ElementOrbit, ModeView, Mode, CriticalProximity}
    for obj in objects:
        cls = type(obj)
        fields = {f.name: getattr(obj, f.name) for f in dataclasses.fields(cls)}
        made = cls(**fields)
        assert type(obj) is cls and obj == made
        assert not hasattr(obj, "__dict__")
        assert pickle.dumps(obj) == pickle.dumps(made)
        assert pickle.dumps(pickle.loads(pickle.dumps(obj))) == pickle.dumps(obj)  # (arrays: by their bytes)
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, dataclasses.fields(cls)[0].name, None)


def test_value_of_builds_a_slotted_dataclass_through_its_builder() -> None:
    fields = {
        "index": 3,
        "eigenvalue": complex(-0.5, 100.0),
        "frequency_rad_s": 100.0,
        "damping_ratio": 0.005,
        "log_decrement": 0.0314,
        "whirl": Whirl.FORWARD,
        "branch": 2,
    }
    mode = value_of(Mode, **fields)
    assert type(mode) is Mode and mode == Mode(**fields)
    assert builder(Mode) is builder(Mode)  # one builder per class
    assert builder(Mode).__slots__ == Mode.__slots__
    with pytest.raises(dataclasses.FrozenInstanceError):
        mode.branch = 4  # type: ignore[misc]
