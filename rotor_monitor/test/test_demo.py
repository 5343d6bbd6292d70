"""The demo: its profile against the engine's own bands, the live view's formatting, and a shortened
demo end to end (real node and simulator processes over DDS, real bag, real report).
"""

from __future__ import annotations

import io
import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from rotor_monitor.demo import (
    BASE_PROFILE,
    AlertEvent,
    DemoPlan,
    LiveState,
    LiveView,
    Outcome,
    Style,
    dwell_speed,
    format_alert,
    format_status,
    margin_needed,
    progress_bar,
)
from rotor_monitor.ros.dds_env import with_dds_env

PACKAGE = Path(__file__).resolve().parent.parent  # the package folder rotor_monitor/ (package.xml, config/)
REPO = PACKAGE.parent  # the repository (bags/, msg_schemas/, scripts/)
CLI_CODE = "import sys; from rotor_monitor.cli import main; sys.exit(main())"
ANSI = re.compile(r"\033\[")


@pytest.fixture(scope="module")
def engine():
    from rotor_monitor.config import default_config_path, load_config
    from rotor_monitor.engine.engine import MonitorEngine

    return MonitorEngine(load_config(default_config_path()))


@pytest.mark.parametrize("scale", [1.0, 0.3])
def test_profile_visits_the_bands_as_designed(engine, scale: float) -> None:
    """Dwell inside every ERROR band for longer than the dwell limit; start-up hold and operation outside."""
    plan = DemoPlan.make(scale)
    watched = [w for w in engine.watched_criticals if w.needs_margin]
    assert watched, "the default rotor has a watched critical in range"
    early = engine.config.monitor.early_warning_band_pct
    times = np.array([t for t, _ in plan.profile])
    speeds = np.array([s for _, s in plan.profile])
    t = np.arange(0.0, plan.duration_s, 0.001)
    v = np.interp(t, times, speeds)
    for w in watched:
        low, high = w.error_band_rad_s()
        c = w.critical.speed_rad_s
        warn_low = c / (1 + (w.margin_if_above_pct + early) / 100)
        warn_high = c / (1 - (w.margin_if_below_pct + early) / 100)
        assert low < 150.0 < high
        assert warn_low > 90.0 and warn_high < 215.0  # start-up hold below, operation above the warning band
        inside = v[(v > low) & (v < high)]
        dwell_s = inside.size * 0.001
        assert dwell_s > plan.dwell_limit_s + 0.5 * scale
    assert plan.dwell_limit_s == pytest.approx(10.0 * scale)
    assert plan.profile[0][1] == plan.profile[-1][1] == 0.0
    assert plan.duration_s == pytest.approx(BASE_PROFILE[-1][0] * scale)


def offline_outcome(engine, plan: DemoPlan, outcome: Outcome) -> Outcome:
    """The demo's profile run offline through ``engine`` (the node's calls), its alerts into ``outcome``."""
    from rotor_monitor.engine.state import MonitorState
    from rotor_monitor.ros.profile import SpeedProfile, sample_profile

    profile = SpeedProfile(tuple(t for t, _ in plan.profile), tuple(s for _, s in plan.profile))
    times, speeds = sample_profile(profile, plan.rate_hz)
    for t_s, speed in zip(times, speeds):
        state = engine.process(round(t_s * 1e9) + 1, float(speed))
        assert isinstance(state, MonitorState)
        outcome.events += [
            AlertEvent(e.stamp_ns / 1e9, int(e.level), e.code, e.active, e.message) for e in state.events
        ]
        outcome.final_level = int(state.level)
    return outcome


def test_profile_through_the_engine_fires_the_expected_alerts() -> None:
    """The shortened profile run offline through the engine (same config override) passes the demo's checks."""
    from dataclasses import replace

    from rotor_monitor.config import default_config_path, load_config
    from rotor_monitor.engine.engine import MonitorEngine

    plan = DemoPlan.make(0.3)
    config = load_config(default_config_path())
    config = replace(config, monitor=replace(config.monitor, dwell_limit_s=plan.dwell_limit_s))
    outcome = offline_outcome(MonitorEngine(config), plan, Outcome())
    assert outcome.ok, outcome.checks()
    # and a run without the dwell does not pass: the check can fail
    no_dwell = Outcome(events=[e for e in outcome.events if e.code != "CRITICAL_DWELL"], final_level=0)
    assert not no_dwell.ok


def test_wet_pump_profile_alerts_only_for_its_worn_case(tmp_path: Path) -> None:
    """config/multistage_pump.yaml: its as-new 1x criticals are critically damped (AF < 2.5, no margin)
    but its worn forward one is not. Governed by both (as shipped) the demo expects the usual alerts,
    which the worn case raises, naming it; governed by the as-new case alone it expects none, and the
    profile run offline through the engine gives none."""
    from dataclasses import replace

    from rotor_monitor.config import load_config
    from rotor_monitor.engine.engine import MonitorEngine

    pump = PACKAGE / "config" / "multistage_pump.yaml"
    dwell = dwell_speed(pump)  # inside the worn critical's band (the base 150 rad/s lies below it)
    (low, high), critical = _worn_band(pump)
    assert dwell != 150.0 and low < dwell < critical < high
    assert dwell_speed(None) == 150.0  # the default rotor's dwell, inside its band
    plan = DemoPlan.make(0.3, dwell_rad_s=dwell)
    top = max(speed for _, speed in plan.profile)
    assert margin_needed(pump, top) and margin_needed(None, top)  # the dry default rotor's too
    config = load_config(pump)
    config = replace(config, monitor=replace(config.monitor, dwell_limit_s=plan.dwell_limit_s))
    both = offline_outcome(MonitorEngine(config), plan, Outcome())
    assert both.ok, both.checks()
    proximity = [e for e in both.events if e.code.startswith("CRITICAL_")]
    assert proximity and all("case wet_worn" in e.message for e in proximity)
    as_new = tmp_path / "as_new.yaml"
    as_new.write_text(pump.read_text().replace("[wet_as_new, wet_worn]", "[wet_as_new]"))
    assert not margin_needed(as_new, top)
    outcome = offline_outcome(MonitorEngine(load_config(as_new)), plan, Outcome(margin_needed=False))
    assert outcome.ok, outcome.checks()
    near = AlertEvent(5.0, 1, "CRITICAL_NEAR", True, "approaching")
    assert not Outcome(events=[*outcome.events, near], final_level=0, margin_needed=False).ok


def _worn_band(pump: Path) -> tuple[tuple[float, float], float]:
    """The ERROR band and speed of the pump's one margined governing critical (its worn forward one)."""
    from rotor_monitor.config import load_config
    from rotor_monitor.engine.engine import MonitorEngine

    engine = MonitorEngine(load_config(pump))
    (worn,) = [w for case in engine.cases for w in case.watched_criticals if w.needs_margin]
    return worn.error_band_rad_s(), worn.critical.speed_rad_s


def live_state(**kw: object) -> LiveState:
    values = {
        "stamp_ns": 1, "speed_rad_s": 150.0, "acceleration_rad_s2": 0.0, "level": 2, "model_applies": True,
        "model_note": "", "critical_rad_s": 155.3, "critical_label": "1x unbalance", "critical_whirl": "backward",
        "margin_pct": 3.5, "required_margin_pct": 26.0, "mode_frequency_rad_s": 155.3, "mode_whirl": "backward",
        "mode_damping_ratio": 0.00135, "mode_log_decrement": 0.0085, "active_alerts": ("CRITICAL_DWELL",),
    }  # fmt: skip
    values.update(kw)
    return LiveState(**values)


def test_live_view_formatting_plain_and_coloured() -> None:
    plain, colour = Style(False), Style(True)
    lines = format_status(live_state(), plain, fraction=0.5, elapsed_s=7.0, total_s=14.0, phase="dwell")
    text = "\n".join(lines)
    assert not ANSI.search(text)
    assert "[" + "#" * 15 + "-" * 15 + "]  50 %" in lines[0]
    assert "speed  150.0 rad/s ( 1432 rpm)" in text  # 150 rad/s = 1432.4 rpm
    assert "nearest critical 155.3 rad/s (1x unbalance, backward) margin 3.5 % (required 26 %)" in text
    assert "zeta 0.0014 (log dec 0.009)" in text and "level ERROR" in text and "CRITICAL_DWELL" in text
    coloured = "\n".join(format_status(live_state(), colour, fraction=0.5, elapsed_s=7, total_s=14, phase="x"))
    assert "\033[31mERROR\033[0m" in coloured  # red
    ok = "\n".join(format_status(live_state(level=0), colour, fraction=0.5, elapsed_s=7, total_s=14, phase="x"))
    assert "\033[32mOK\033[0m" in ok  # green
    standstill = format_status(
        live_state(model_applies=False, model_note="standstill", margin_pct=9e8),
        plain, fraction=1, elapsed_s=1, total_s=1, phase="x",
    )  # fmt: skip
    assert "margin > 1000 %" in standstill[1] and "model not applied: standstill" in standstill[2]
    event = AlertEvent(3.25, 2, "CRITICAL_PROXIMITY", True, "inside the required margin")
    assert format_alert(event, plain) == "  t   3.25 s  ERROR  raised  CRITICAL_PROXIMITY: inside the required margin"
    assert progress_bar(2.0, 10) == "[##########] 100 %" and progress_bar(-1, 4) == "[----]   0 %"
    # not a terminal: no escape sequences at all, status lines rate-limited
    stream = io.StringIO()
    view = LiveView(stream, plain_period_s=3600)
    view.line(format_alert(event, view.style))
    view.status(lines)
    view.status(lines)  # within the period: not repeated
    out = stream.getvalue()
    assert not ANSI.search(out) and out.count("[###") == 1


# The two end-to-end demos below play their profiles in real time (about 15 s each, at about half a
# core), each in a network + mount namespace of its own (the demo unshares as root), so nothing of one
# can reach the other. The fixture starts every one of them the run has selected at once, when the
# first of them needs it; each test then waits for its own and checks it exactly as if it had run
# alone (CI time: they overlap instead of running one after the other, about 25 s).
PUMP = PACKAGE / "config" / "multistage_pump.yaml"
DEMO_ARGS = {
    "test_quick_demo_end_to_end": lambda work: ["demo", "--quick", "--bags", str(work / "bags"),
                                                "--out", str(work / "out")],
    "test_worn_pump_demo_end_to_end": lambda work: ["demo", "--quick", "--no-report", "--config", str(PUMP), "--worn",
                                                    "--bags", str(work / "bags"), "--out", str(work / "out")],
}  # fmt: skip


@dataclass
class DemoRun:
    """One `rotor-monitor ARGS` demo process, started ahead of its test."""

    work: Path
    popen: subprocess.Popen

    def result(self, timeout_s: float) -> subprocess.CompletedProcess:
        try:
            out, err = self.popen.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.popen.kill()
            out, err = self.popen.communicate()
            message = f"the demo did not end within {timeout_s:g} s:\n{out[-4000:]}\n{err[-3000:]}"
            raise AssertionError(message) from None
        return subprocess.CompletedProcess(self.popen.args, self.popen.returncode, out, err)


@pytest.fixture(scope="module")
def demos(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory):
    selected = {item.originalname for item in request.session.items if item.module is request.module}
    env = with_dds_env(os.environ)
    env.pop("ROS_DOMAIN_ID", None)
    runs: dict[str, DemoRun] = {}
    try:
        for name, args in DEMO_ARGS.items():
            if name in selected:
                work = tmp_path_factory.mktemp(name.removeprefix("test_"))
                popen = subprocess.Popen([sys.executable, "-c", CLI_CODE, *args(work)], stdout=subprocess.PIPE,
                                         stderr=subprocess.PIPE, text=True, cwd=REPO, env=env)  # fmt: skip
                runs[name] = DemoRun(work, popen)
        yield runs
    finally:
        for run in runs.values():
            if run.popen.poll() is None:
                run.popen.kill()
                run.popen.communicate()


@pytest.mark.timeout(180)
def test_quick_demo_end_to_end(demos: dict[str, DemoRun]) -> None:
    """`rotor-monitor demo --quick`: exit 0, the bag and report it prints exist, every check passed."""
    from test.test_report import generic_analyzers, matches, mcap_messages

    run = demos["test_quick_demo_end_to_end"]
    bags, out = run.work / "bags", run.work / "out"
    proc = run.result(170)
    output = proc.stdout
    assert proc.returncode == 0, f"stdout:\n{output[-4000:]}\nstderr:\n{proc.stderr[-3000:]}"
    assert not ANSI.search(output)  # stdout is a pipe: no colours
    bag = Path(re.search(r"^bag: (.+)$", output, re.M).group(1))
    report = Path(re.search(r"^report: (.+)$", output, re.M).group(1))
    assert bag.is_absolute() or (REPO / bag).exists()
    bag = bag if bag.is_absolute() else REPO / bag
    report = report if report.is_absolute() else REPO / report
    assert bag.parent == bags.resolve() and (bag / "metadata.yaml").is_file()
    assert report.is_file() and report.parent == out.resolve() / bag.name
    assert output.count("  ok   ") == 5 and "MISSING" not in output
    for code in ("CRITICAL_PROXIMITY", "CRITICAL_DWELL", "CRITICAL_TRANSIT"):
        assert re.search(rf"^  t +[\d.]+ s  \w+ +\w+ +{code}: ", output, re.M), code
    # the bag holds what the node published, read with mcap (not the report's reader)
    states = mcap_messages(bag, "/rotor_monitor/state")
    alerts = mcap_messages(bag, "/rotor_monitor/alerts")
    assert len(states) > 0.8 * 0.3 * BASE_PROFILE[-1][0] * 50  # samples at 50 Hz (a few may be late)
    assert {"CRITICAL_PROXIMITY", "CRITICAL_DWELL", "CRITICAL_TRANSIT"} <= {m.code for _, m in alerts}
    assert max(m.speed_raw_rad_s for _, m in states) == pytest.approx(225.0, abs=3.0)  # the top of the profile
    # the node's real /diagnostics statuses: each grouped exactly once by the shipped aggregator config
    import yaml

    diagnostics = mcap_messages(bag, "/diagnostics")
    names = {s.name for _, m in diagnostics for s in m.status}
    assert len(names) == 4, names
    params = yaml.safe_load((PACKAGE / "config" / "diagnostic_aggregator.yaml").read_text())["analyzers"][
        "ros__parameters"
    ]
    analyzers = generic_analyzers({k: v for k, v in params.items() if k != "path"}, params["path"])
    for name in names:
        assert sum(matches(a, name) for _, a in analyzers) == 1, name
    hardware = {s.hardware_id for _, m in diagnostics for s in m.status}
    import json

    layout = json.loads((PACKAGE / "config" / "foxglove_layout.json").read_text())
    detail = layout["configById"]["DiagnosticStatusPanel!diagnosticdetail"]
    assert detail["selectedName"] in names and detail["selectedHardwareId"] in hardware
    assert f"session report: {bag.name}" in report.read_text()


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_live_view_on_a_terminal_redraws_in_place(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("NO_COLOR", raising=False)
    stream = _Tty()
    view = LiveView(stream)
    assert view.tty and view.style.colour
    view.status(["a", "b", "c"])
    view.status(["d", "e", "f"])  # moves up 3 lines and clears before drawing again
    view.line("alert")  # an alert goes above the block: the block is cleared first
    out = stream.getvalue()
    assert out == "a\nb\nc\n\033[3F\033[Jd\ne\nf\n\033[3F\033[Jalert\n"
    monkeypatch.setenv("NO_COLOR", "1")  # https://no-color.org
    assert not LiveView(_Tty()).style.colour


def test_live_view_shows_the_critical_nearest_its_margin_over_the_governing_cases() -> None:
    """With several governing cases the live view shows, of every case's nearest criticals, the one
    with the least margin to spare (actual minus required), naming its case; a RotorState without
    cases (recorded before they existed) shows its own nearest critical."""
    from dataclasses import replace

    from rotor_monitor.config import load_config
    from rotor_monitor.demo import live_state_of
    from rotor_monitor.engine.engine import MonitorEngine
    from rotor_monitor.ros import convert

    engine = MonitorEngine(load_config(PACKAGE / "config" / "multistage_pump.yaml"))
    for k in range(200):
        state = engine.process(k * 10_000_000 + 1, 150.0 + 0.1 * k)  # up to 170 rad/s
    msg = convert.rotor_state_msg(state)
    live = live_state_of(msg)
    # as new: 173.2 rad/s above, critically damped (0 % required); worn: 177.9 above, 11.4 % required
    assert (round(live.critical_rad_s, 1), live.critical_case) == (177.9, "wet_worn")
    assert live.margin_pct - live.required_margin_pct < 0.0  # inside the worn critical's band
    text = "\n".join(format_status(live, Style(False), fraction=0.5, elapsed_s=1, total_s=2, phase="x"))
    assert "nearest critical 177.9 rad/s (1x unbalance, forward, case wet_worn)" in text
    old = live_state_of(convert.rotor_state_msg(replace(state, cases=())))
    assert (round(old.critical_rad_s, 1), old.critical_case) == (173.2, "")


@pytest.mark.timeout(240)
def test_worn_pump_demo_end_to_end(
    demos: dict[str, DemoRun], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`rotor-monitor demo --quick --config multistage_pump.yaml --worn`: the node runs the as-new model,
    the simulated pump's seals are worn to 3 times as new and its four probes' 1x vectors come at every
    revolution. Every check passes (CRITICAL_SHIFT and SEAL_WEAR too); ~/condition came over DDS to the
    live view; the bag (read with mcap) holds the vectors, the conditions (clearance factor 3 +- 0.1, the
    unbalance the simulator put in to 10 %), the SEAL_WEAR ERROR on ~/alerts and the rotor condition
    status at ERROR on /diagnostics; the proximity alerts are the worn case's, naming it, and every
    RotorState carries both governing cases with the orbits at the 2 bearings and 5 seals; `replay
    --verify` reproduces states (cases included), alerts and conditions as the engine gives them
    offline; a bad --vibration-topic is refused before anything is written."""
    import math

    from rotor_monitor.config import load_config
    from rotor_monitor.ros.vibration_sim import default_unbalance, true_model
    from test.test_report import mcap_messages

    pump = PUMP
    proc = demos["test_worn_pump_demo_end_to_end"].result(200)
    output = proc.stdout
    assert proc.returncode == 0, f"stdout:\n{output[-4000:]}\nstderr:\n{proc.stderr[-3000:]}"
    assert output.count("  ok   ") == 7 and "MISSING" not in output
    assert "seals are worn to 3 times their as-new clearance" in output
    assert re.search(r"^condition after the run-down \d+\.\.\d+ rad/s: seal clearances 3\.00 \+- ", output, re.M)
    bag = Path(re.search(r"^bag: (.+)$", output, re.M).group(1))
    bag = bag if bag.is_absolute() else REPO / bag
    vectors = mcap_messages(bag, "/vibration")
    assert {m.probe for _, m in vectors} == {"inboard_x", "inboard_y", "outboard_x", "outboard_y"}
    assert len(vectors) > 4 * 100  # every probe at every revolution (up to 36 a second)
    conditions = [m for _, m in mcap_messages(bag, "/rotor_monitor/condition")]
    last = [c for c in conditions if c.transients >= 1][-1]
    assert last.direction == "run-down" and abs(last.clearance_factor - 3.0) <= 0.1
    config = load_config(pump)
    (truth,) = default_unbalance(true_model(config, 3.0), config)
    assert last.has_unbalance and last.unbalance_kg_m == pytest.approx(truth.magnitude_kg_m, rel=0.1)
    assert abs(math.remainder(last.unbalance_phase_rad - truth.phase_rad, 2 * math.pi)) < math.radians(10)
    alerts = [m for _, m in mcap_messages(bag, "/rotor_monitor/alerts")]
    wear = [a for a in alerts if a.code == "SEAL_WEAR" and a.active]
    assert wear and wear[-1].level == 2 and wear[-1].concern == "rotor_condition"
    assert any(a.code == "CRITICAL_SHIFT" and a.active and "case wet_as_new" in a.message for a in alerts)
    proximity = [a for a in alerts if a.concern == "critical_speed_proximity"]
    assert {"CRITICAL_PROXIMITY", "CRITICAL_DWELL"} <= {a.code for a in proximity}
    assert all("case wet_worn" in a.message for a in proximity)
    top = max((m for _, m in mcap_messages(bag, "/rotor_monitor/state")), key=lambda m: m.speed_raw_rad_s)
    assert [c.name for c in top.cases] == ["wet_as_new", "wet_worn"]
    assert [o.element for o in top.cases[1].orbits] == ["bearing"] * 2 + ["seal"] * 5
    condition_statuses = [
        s for _, m in mcap_messages(bag, "/diagnostics") for s in m.status if s.name.endswith(": rotor condition")
    ]
    assert condition_statuses and condition_statuses[-1].level == 2
    values = {v.key: v.value for v in condition_statuses[-1].values}
    assert int(values["transients_analysed"]) >= 2 and float(values["inboard_x_warn_um_pp"]) > 0.0
    from rotor_monitor.cli import main

    assert main(["replay", str(bag), "-o", str(tmp_path / "replayed"), "--verify", "--quiet"]) == 0
    replayed = [m for _, m in mcap_messages(tmp_path / "replayed", "/rotor_monitor/condition")]
    np.testing.assert_array_equal([c.clearance_factor for c in replayed], [c.clearance_factor for c in conditions])
    # a bad --vibration-topic is refused before anything is written: not a vector topic, or no probes
    for extra, fragment in (
        (["--vibration-topic", "/rotor_monitor/state"], f"Vector topic of {bag} (those: /vibration)"),
        (["--vibration-topic", "/vibration", "--config", str(PACKAGE / "config" / "pump_rotor.yaml")],
         "--vibration-topic /vibration: the config has no probes (rotor.probes)"),
    ):  # fmt: skip
        capsys.readouterr()
        assert main(["replay", str(bag), "-o", str(tmp_path / "refused"), "--quiet", *extra]) == 2
        err = capsys.readouterr().err
        assert fragment in err and "Traceback" not in err, err
        assert not (tmp_path / "refused").exists()


def test_worn_demo_refuses_a_config_without_probes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from rotor_monitor.cli import main
    from rotor_monitor.cli.demo import DEFAULT_WORN
    from rotor_monitor.demo import DEFAULT_WORN_FACTOR

    assert DEFAULT_WORN == DEFAULT_WORN_FACTOR  # the CLI's copy (it does not import the demo, to start fast)

    assert main(["demo", "--worn", "--no-namespace"]) == 2
    err = capsys.readouterr().err
    assert "rotor-monitor demo: error: --worn: the config" in err and "pump_rotor.yaml has no probes (rotor" in err
    import yaml

    dry = yaml.safe_load((PACKAGE / "config" / "multistage_pump.yaml").read_text())
    del dry["rotor"]["seals"]
    dry["cases"] = [{"name": "dry", "seals": False}]
    dry["governing_cases"] = ["dry"]
    path = tmp_path / "pump_without_seals.yaml"
    path.write_text(yaml.safe_dump(dry))
    assert main(["demo", "--worn", "--no-namespace", "--config", str(path)]) == 2
    assert "pump_without_seals.yaml has no annular seals (rotor.seals)" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["demo", "--worn", "4"])
    assert "expected a clearance factor from 1 to 3" in capsys.readouterr().err
