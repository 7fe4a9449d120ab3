"""The scenarios end to end: braking stops the arm short of the obstacle, without braking it
collides; the CLI's outputs, and its refusal of bad input (exit 2, no files)."""

import json
from types import SimpleNamespace

import numpy as np
import pytest

from drake_brake.braking import Propagation
from drake_brake.clock import ManualClock
from drake_brake.commands import cli
from drake_brake.prediction import Predictor, make_predictor
from drake_brake.runner import format_summary, run
from drake_brake.scenario import DIAGRAMS_DIR, load_scenario
from drake_brake.summary import _drift_after_hold

BOUND_FLAGS = (
    "latency_bound_exceeded",
    "payload_bound_exceeded",
    "mass_scale_bound_exceeded",
    "model_bound_exceeded",
)
SUMMARY_KEYS = {
    "scenario",
    "controller",
    "predictor",
    "threshold_m",
    "braked",
    "trigger_time_s",
    "stop_time_s",
    "min_distance_m",
    "final_distance_m",
    "collided",
    "recording",
    "recording_bytes",
    "real_time_factor",
    "prediction_compute_ms_median",
    "prediction_compute_ms_p99",
    "drift_after_rest_m",
    "drift_after_rest_rad",
    "drift_after_hold_m",
    "drift_after_hold_rad",
    "braking_gravity_ratio",
    "braking_gravity_joint",
    "effort_gravity_ratio",
    "effort_gravity_joint",
    "warnings",
}


@pytest.fixture(scope="module")
def sphere():
    """The default scenario: Table 6.1's sphere, varying-inertia prediction."""
    return run(load_scenario())


def test_sphere_varying_inertia_stops_about_epsilon_short(sphere):
    s = sphere.summary
    assert (s["scenario"], s["predictor"], s["controller"]) == (
        "sphere",
        "varying_inertia",
        "simultaneous",
    )
    eps = s["threshold_m"]
    assert s["braked"] and not s["collided"]
    assert s["stop_time_s"] > s["trigger_time_s"] > 0
    assert eps - 0.005 <= s["final_distance_m"] <= eps + 0.01
    assert s["min_distance_m"] >= eps - 0.005
    assert s["predicted_distance_at_trigger_m"] <= eps


def test_constant_inertia_misses_epsilon_by_more_than_varying_inertia(sphere):
    """Table 6.1 on the drive-train arm: joints 2 and 4 move during the 0.2 s stop, so the
    inertia frozen at the trigger shows (measured: constant 8.2 mm from ε, varying 0.0 mm; the
    thesis: 97 mm and 8.5 mm)."""
    constant = run(load_scenario("sphere_constant")).summary
    varying = sphere.summary
    eps = varying["threshold_m"]
    assert constant["braked"] and not constant["collided"]
    error = {s["predictor"]: abs(s["final_distance_m"] - eps) for s in (constant, varying)}
    assert error["constant_inertia"] > error["varying_inertia"] + 0.003


def test_logs_line_up_with_the_trigger(sphere):
    """d̂ is timed by when it was computed: the first fired sample is at the trigger time, and
    before it every d̂ was above ε."""
    k = int(np.argmax(sphere.fired > 0.5))
    assert sphere.predicted_t[k] == pytest.approx(sphere.trigger_time)
    assert np.all(sphere.predicted_distance[:k] > sphere.scenario.threshold)
    assert np.all(sphere.fired[k:] == 1.0)  # latched
    # After the trigger the torque is the braking controller's: the arm is at rest by stop_time.
    at_rest = sphere.t >= sphere.stop_time
    assert np.all(np.abs(sphere.v[at_rest]) <= 0.05)


def test_cli_writes_recording_plots_and_summary(tmp_path):
    out, summary = tmp_path / "out", tmp_path / "summary.json"
    rc = cli.main(
        ["simulate", "--scenario-text", "duration: 0.3", "--out", str(out), "--json", str(summary)]
    )
    assert rc == 0
    s = json.loads(summary.read_text())
    assert SUMMARY_KEYS <= set(s)
    assert s["scenario"] == "sphere" and s["simulated_time_s"] == pytest.approx(0.3)
    for name in (
        "recording.html",
        "distance.png",
        "ee_path.png",
        "joints.png",
        "summary.json",
        "scenario.yaml",
    ):
        assert (out / name).stat().st_size > 0, name
    assert s["recording"] == str(out / "recording.html")
    assert s["recording_bytes"] == (out / "recording.html").stat().st_size
    assert f"recording.html ({s['recording_bytes'] / 1e6:.1f} MB)" in format_summary(s)
    assert json.loads((out / "summary.json").read_text()) == s
    html = (out / "recording.html").read_text()
    assert "<script" in html and "http://" not in html.split("<script", 1)[0]
    assert load_scenario(out / "scenario.yaml").duration == 0.3


def test_without_braking_the_same_motion_collides():
    r = run(load_scenario("sphere", override="braking_enabled: false"))
    s = r.summary
    assert not s["braked"] and s["trigger_time_s"] is None
    assert s["collided"] and s["min_distance_m"] < -0.05
    # The nominal motion is followed: the arm ends at the last waypoint, at joint speeds within
    # the limits, ticking at the control rate.
    np.testing.assert_allclose(r.q[-1], r.scenario.motion.waypoints[-1], atol=2e-3)
    assert s["peak_joint_velocity_ratio"] < 1.0
    np.testing.assert_allclose(np.diff(r.t), r.scenario.control_period, atol=1e-9)
    assert r.ee.shape == (len(r.t), 3) and r.distance.shape == r.t.shape


@pytest.mark.slow
def test_plane_sweep_final_distance_grows_with_epsilon(tmp_path, capsys):
    out, summary = tmp_path / "out", tmp_path / "sweep.json"
    rc = cli.main(
        [
            "simulate",
            "plane",
            "--sweep-threshold",
            "0.05,0.10,0.15",
            "--out",
            str(out),
            "--json",
            str(summary),
            "--no-plots",
        ]
    )
    assert rc == 0
    runs = json.loads(summary.read_text())["runs"]
    assert [r["threshold_m"] for r in runs] == [0.05, 0.10, 0.15]
    final = [r["final_distance_m"] for r in runs]
    assert all(r["braked"] and not r["collided"] for r in runs)
    assert all(d > 0 for d in final)
    assert final[0] < final[1] < final[2]
    assert "threshold ε [m]" in capsys.readouterr().out
    for r in runs:
        assert (out / f"eps_{r['threshold_m']:.3f}" / "recording.html").is_file()


BAD_INPUT = [
    (["--scenario-text", "thershold: 0.1"], "thershold: unknown key"),
    (
        ["--scenario-text", "scene: {obstacles: [!Sphere {radius: -0.2}]}"],
        "scene.obstacles[0].radius must be in (0, 100] m, got -0.2",
    ),
    (["--scenario-text", "threshold: -0.05"], "threshold (ε) must be ≥ 0 m"),
    (
        ["--scenario-text", "motion: {waypoints: [[0, 3.0, 0, 0, 0, 0, 0]], durations: [9]}"],
        "motion.waypoints[0]: lwr_a2 = 3 rad is outside the joint limits",
    ),
    (
        ["--scenario-text", "braking: {controller: emergency}"],
        "braking.controller: unknown 'emergency'",
    ),
    (["no_such_scenario"], "scenario: no such file 'no_such_scenario'"),
    (["plane", "--sweep-threshold", "0.05,-0.1"], "--sweep-threshold: every threshold ε must be"),
]


@pytest.mark.parametrize("args, message", BAD_INPUT)
def test_bad_input_exits_2_and_writes_nothing(tmp_path, capsys, args, message):
    out, summary = tmp_path / "out", tmp_path / "summary.json"
    rc = cli.main(["simulate", *args, "--out", str(out), "--json", str(summary)])
    assert rc == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err
    assert list(tmp_path.iterdir()) == []


def test_bad_scenario_file_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "name: bad\nscene:\n  obstacles:\n    - !Sphere {radius: 0.1, centre: [0, 0, 1]}\n"
    )
    rc = cli.main(["simulate", str(bad), "--out", str(tmp_path / "out")])
    assert rc == 2
    assert "scene.obstacles[0].centre: unknown key" in capsys.readouterr().err
    assert [p.name for p in tmp_path.iterdir()] == ["bad.yaml"]


@pytest.mark.slow
def test_meshcat_mode_serves_prints_the_url_and_returns_when_nobody_is_there(tmp_path):
    """--meshcat paces the run at wall-clock speed and waits for Enter; with stdin closed (no
    person watching, as in CI) it must neither hang nor skip its outputs."""
    import subprocess
    import sys

    out = tmp_path / "out"
    done = subprocess.run(
        [sys.executable, "-m", "drake_brake.commands.cli", "simulate", "--meshcat", "--no-plots"]
        + ["--scenario-text", "duration: 0.2", "--out", str(out)],
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert "Meshcat: http://localhost:" in done.stdout
    assert "replayable at http://localhost:" in done.stdout
    assert (out / "recording.html").stat().st_size > 0


# How far inside ε each predictor may let sphere_fast end, m. Constant inertia freezes M, C q̇ and
# g at the trigger for the drive-train arm's ~0.2 s stop, while the arm reaches down: measured
# 10.8 mm inside ε (varying inertia 1.0 mm, one tick's approach).
FAST_INSIDE_EPSILON = {"constant_inertia": 0.015, "varying_inertia": 0.005}


@pytest.mark.parametrize("predictor", ["constant_inertia", "varying_inertia"])
def test_fast_gravity_loaded_motion_is_stopped_short(predictor):
    """sphere_fast: joints 2 and 4 near their velocity limits, braking against gravity for ~0.2 s
    (the drive-train arm). Braked, the arm stops about ε short; unguarded, the same motion runs
    into the sphere."""
    scenario = load_scenario("sphere_fast", override=f"predictor: {{name: {predictor}}}")
    s = run(scenario).summary
    eps = s["threshold_m"]
    assert s["braked"] and not s["collided"]
    assert s["peak_joint_velocity_ratio"] > 0.8
    assert s["braking_duration_s"] > 0.15
    assert eps - FAST_INSIDE_EPSILON[predictor] <= s["final_distance_m"] <= eps + 0.01
    if predictor == "varying_inertia":
        unguarded = run(load_scenario("sphere_fast", override="braking_enabled: false")).summary
        assert unguarded["collided"] and unguarded["min_distance_m"] < -0.05


# --- two models, not one: the truth differs; the stop holds ------------------------------------

# 2 kg at 5 cm along the flange axis, a cylinder's moments (the flange's own are ~1e-4 kg·m²).
PAYLOAD_2KG = "truth: {payload: {mass: 2.0, com: [0, 0, 0.05], inertia: [0.002, 0.002, 0.002]}}"
DRIFT_BOUND_M = 1e-3  # m, the end effector after rest


def _run_sphere(*parts: str):
    return run(load_scenario("sphere", override="{" + ", ".join(parts) + "}"))


@pytest.fixture(scope="module")
def unknown_payload():
    """The controllers, the law and the predictor do not know of the 2 kg."""
    return _run_sphere(PAYLOAD_2KG, "known: {payload_mass: [0, 0]}")


def test_the_hold_changes_nothing_before_rest(sphere):
    no_hold = _run_sphere("hold: {enabled: false}")
    assert no_hold.trigger_time == sphere.trigger_time
    assert no_hold.stop_time == sphere.stop_time
    k = int(np.searchsorted(sphere.t, sphere.stop_time))
    np.testing.assert_array_equal(no_hold.q[: k + 1], sphere.q[: k + 1])
    np.testing.assert_array_equal(no_hold.tau[: k + 1], sphere.tau[: k + 1])
    # At rest means |q̇_i| ≤ rest_velocity, not 0: the hold (critically damped at ω) catches each
    # joint within rest_velocity / (e·ω) of where it was (measured 1.4e-5 rad against 1.8e-5).
    s = sphere.scenario
    assert s.hold.damping_ratio == 1.0
    assert sphere.summary["drift_after_rest_rad"] <= s.rest_velocity / (np.e * s.hold.frequency)


def test_an_unknown_payload_brakes_and_holds(unknown_payload):
    """Beyond the declared bound (the safety layer is told of no payload) the run is flagged, not
    vouched for: on the sphere's gravity-loaded reach the 2 kg it does not know of lengthens the
    stop (0.32 s against 0.21 s) and the arm ends 37 mm inside the sphere. It still holds."""
    s = unknown_payload.summary
    assert s["braked"] and s["payload_bound_exceeded"] and s["stop_time_s"] is not None
    assert s["drift_after_rest_m"] < DRIFT_BOUND_M


def test_a_payload_known_as_a_range_brakes_and_holds():
    s = _run_sphere(PAYLOAD_2KG, "known: {payload_mass: [0, 3]}").summary
    assert s["braked"] and not s["collided"] and s["stop_time_s"] is not None
    assert s["drift_after_rest_m"] < DRIFT_BOUND_M
    assert s["drift_after_rest_rad"] < 1e-3


def test_without_the_hold_an_unknown_payload_sags(unknown_payload):
    """The law alone compensates the model's gravity: the arm creeps down (dead-beat on the model
    leaves q̇ = dt·M⁻¹Δg; with the drive train's rotor inertias in M that is ~3e-3 rad/s, below
    rest_velocity, so the run calls it at rest while it creeps on)."""
    end = float(unknown_payload.t[-1])
    sagging = _run_sphere(
        PAYLOAD_2KG, "known: {payload_mass: [0, 0]}", "hold: {enabled: false}", f"duration: {end}"
    )
    # From when the held arm came to rest to the end: unheld, it creeps down (measured 0.17 mm in
    # 0.1 s); held, it keeps the hold's static offset under the unknown weight, Δg/(M ω²) at each
    # joint, ~1e-4 rad at the shoulder's 12 N·m (measured 0.026 mm at the flange).
    start = unknown_payload.stop_time
    for r, low, high in ((sagging, 1e-4, np.inf), (unknown_payload, 0.0, 5e-5)):
        k = int(np.searchsorted(r.t, start))
        moved = float(np.max(np.linalg.norm(r.ee[k:] - r.ee[k], axis=1)))
        assert low <= moved < high, (moved, r.scenario.hold.enabled)


def test_joint_friction_still_brakes_short_and_holds():
    """1–5 N·m of Coulomb friction on the big joints; the distal ones stay small, since
    tanh(q̇/smoothing) makes them stiff for the explicit integrator (joint 7: 7e-5 kg·m²)."""
    s = _run_sphere(
        "truth: {friction: {coulomb: [5, 5, 3, 3, 1, 0.5, 0.01], "
        "viscous: [1, 1, 0.5, 0.5, 0.1, 0.05, 0.001], smoothing: 0.05}}"
    ).summary
    assert s["braked"] and not s["collided"]
    assert s["min_distance_m"] > s["threshold_m"] - 0.005
    assert s["drift_after_rest_m"] < DRIFT_BOUND_M


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(p.stem for p in DIAGRAMS_DIR.glob("*.yaml")))
def test_every_shipped_scenario_brakes_without_collision_under_its_bounds(name):
    s = run(load_scenario(name)).summary
    assert s["braked"] and not s["collided"]
    assert not s["latency_bound_exceeded"] and not s["payload_bound_exceeded"]
    assert s["final_distance_m"] > 0.0
    assert s["drift_after_rest_m"] is not None  # it came to rest, and held


@pytest.mark.slow
def test_the_real_arm_scenario_holds_within_its_noise():
    """sphere_real: drive-train arm, 1 + 1 ticks of latency, quantisation, noise, a 2 kg payload
    known as [0, 3] kg. After the stop the hold keeps the flange still to within what the noise
    on q (σ_q) can move it through the hold's stiffness: 5 σ_q over the arm's 1.2 m reach."""
    scenario = load_scenario("sphere_real")
    s = run(scenario).summary
    assert s["braked"] and not s["collided"]
    assert s["final_distance_m"] > scenario.threshold - 0.003  # ε, one tick's approach at most
    assert s["drift_after_rest_m"] < 5 * scenario.sensing.position_noise * 1.2
    assert s["sensing"]["filtered"] and "(seed 1, filtered)" in format_summary(s)
    # From the latch on, the motion the hold had to stop included: within 1 mm (the latch waits
    # for the estimate at rest within its own noise; latching on 3σ of the raw σ_v, the arm
    # still moved at 0.18 rad/s there).
    assert s["drift_after_hold_m"] < 1e-3


def test_drift_after_hold_counts_from_the_latch():
    """The largest true flange and joint displacement from the latch tick on (hold_time, as the
    runner logs it: one period before the first `holding` sample); None without a latch."""
    t = np.arange(6) * 0.001
    q = np.zeros((6, 7))
    q[:, 1] = [0.0, 0.0, 0.001, 0.003, 0.002, 0.002]
    ee = np.zeros((6, 3))
    ee[:, 0] = [0.5, 0.2, 0.0, 0.0004, 0.0009, 0.0007]  # flange, m
    r = SimpleNamespace(t=t, q=q, ee=ee, hold_time=0.003 - 0.001)  # latched at t = 0.002 s
    assert _drift_after_hold(r) == {
        "drift_after_hold_m": pytest.approx(0.0009),
        "drift_after_hold_rad": pytest.approx(0.002),
    }
    r.hold_time = None
    assert _drift_after_hold(r) == {"drift_after_hold_m": None, "drift_after_hold_rad": None}


PAYLOAD_3KG = "payload: {mass: 3.0, com: [0.0, 0.0, 0.05], inertia: [0.003, 0.003, 0.003]}"
# Each imperfection at its declared bound (the safety layer told of it), on the drive-arm sphere.
AT_BOUND = {
    "latency": "{sensing: {latency_ticks: 1}, actuation: {latency_ticks: 1}}",
    "noise": "sensing: {position_resolution: 1.0e-5, position_noise: 5.0e-4, velocity_noise: 0.05}",
    "payload_top_of_range": f"{{truth: {{{PAYLOAD_3KG}}}, known: {{payload_mass: [0, 3]}}}}",
    "mass_scale_top_of_range": "{truth: {mass_scale: 1.1}, known: {mass_scale: [0.9, 1.1]}}",
}


@pytest.mark.parametrize("imperfection", sorted(AT_BOUND))
def test_each_imperfection_at_its_declared_bound_brakes_short_and_holds(imperfection):
    scenario = load_scenario("sphere", override=AT_BOUND[imperfection])
    s = run(scenario).summary
    assert s["braked"] and not s["collided"]
    assert not any(s[k] for k in BOUND_FLAGS)
    # ε less the prediction's own error on this motion (varying inertia, no imperfection:
    # 0.0500 m) and the noise's effect on the predicted stop.
    assert s["final_distance_m"] > scenario.threshold - 0.005
    assert s["hold_time_s"] is not None and s["drift_after_rest_m"] < DRIFT_BOUND_M


BEYOND = {
    "latency_bound_exceeded": "sensing: {latency_ticks: 3, assumed_latency_ticks: 1}",
    "payload_bound_exceeded": f"truth: {{{PAYLOAD_3KG}}}",
    "mass_scale_bound_exceeded": "truth: {mass_scale: 1.1}",
    "model_bound_exceeded": (
        "robot: {model: package://drake_brake_models/lwr4plus.urdf}, "
        "truth: {model: package://drake_brake_models/lwr4plus_drive.urdf}"
    ),
}


@pytest.mark.parametrize("flag", sorted(BEYOND))
def test_each_imperfection_beyond_its_bound_is_flagged(flag):
    s = run(load_scenario("sphere", override=f"{{{BEYOND[flag]}, duration: 0.05}}"))
    flags = {k for k in BOUND_FLAGS if s.summary[k]}
    assert flags == {flag}
    assert "outside" in format_summary(s.summary)


@pytest.mark.slow
def test_a_payload_beyond_its_declared_range_is_reported_not_vouched_for():
    scenario = load_scenario("sphere_real", override="truth: {payload: {mass: 4.0}}")
    s = run(scenario).summary
    assert s["payload_bound_exceeded"]
    assert "WARNING: payload 4 kg outside the declared range [0, 3] kg" in format_summary(s)


def test_a_known_optimistic_prediction_is_called_a_baseline():
    s = load_scenario(
        "sphere",
        override="{braking: {controller: hypercube}, predictor: {name: constant_inertia}}",
    )
    summary = run(s).summary
    assert summary["baseline_prediction"] and not summary["guarantee"]["carried"]
    text = format_summary(summary)
    assert "does not carry the ε guarantee" in text and "ε guarantee: NOT carried" in text
    # The baseline ends here further inside ε than the tick's allowance, and is told so.
    assert [w["code"] for w in summary["warnings"]] == ["guarantee_missed", "baseline_pairing"]
    assert summary["guarantee_margin_m"] < 0.0
    plain = run(load_scenario("sphere")).summary
    assert not plain["baseline_prediction"] and plain["warnings"] == []
    assert plain["guarantee"]["carried"] and "ε guarantee: carried" in format_summary(plain)


class _Late(Predictor):
    """The scenario's varying-inertia prediction, `wall` s late on `clock` (spending `cpu` s of
    the thread's CPU time) at the calls `late` (None: every call; call 0 is the run's warm-up,
    call 1 at initialization, call k ≥ 2 at the tick (k − 2) ms). The clock stands still
    otherwise, so that only the planted ticks overrun, whatever the machine's load."""

    name = "late_stub"
    supports = frozenset(Propagation)

    def __init__(self, *, robot, law, clock, wall=0.003, cpu=0.0, late=None):
        super().__init__(robot=robot, law=law)
        self.inner = make_predictor("varying_inertia", robot=robot, law=law)
        self.clock, self.wall, self.cpu, self.late, self.calls = clock, wall, cpu, late, 0

    def predict(self, q, v):
        if self.late is None or self.calls in self.late:
            self.clock.advance(self.wall, cpu=self.cpu)
        self.calls += 1
        return self.inner.predict(q, v)


def _late_run(override, **late):
    clock = ManualClock()
    return run(
        load_scenario("sphere", override=override),
        predictor_factory=lambda robot, law: _Late(robot=robot, law=law, clock=clock, **late),
        clock=clock,
    ).summary


def test_with_a_deadline_an_overrunning_prediction_brakes_at_once():
    """predictor.deadline: a prediction that always overruns the period fires the trigger at the
    first tick; without the deadline simulated time waits for it."""
    for deadline, fired_at in ((True, 0.0), (False, None)):
        override = f"{{predictor: {{deadline: {str(deadline).lower()}}}, duration: 0.02}}"
        summary = _late_run(override)
        assert summary["deadline_enforced"] is deadline
        assert summary["trigger_time_s"] == fired_at
        assert summary["prediction_overruns"] == summary["prediction_ticks"]
        assert summary["tick_overruns"] == summary["prediction_ticks"]
        assert summary["tick_overruns_cpu"] == 0  # waiting: the wall's time, not the CPU's
        # With the deadline the stop is the overrun's; without, nothing fired.
        assert summary["stopped_by_overrun"] is deadline
        assert summary["false_stop_by_overrun"] is deadline  # the arm at rest, far from ε
        assert summary["held_ticks"] == 0


def test_a_tick_over_the_period_in_cpu_time_is_counted_apart_from_the_machines_stalls():
    """tick_overruns counts the wall clock's overruns; tick_overruns_cpu those of them that
    the computation itself made (a waiting predictor makes none: see above)."""
    summary = _late_run("{duration: 0.02}", cpu=0.003)
    assert summary["tick_overruns"] == summary["prediction_ticks"] > 0
    assert summary["tick_overruns_cpu"] == summary["tick_overruns"]
    assert "of them in CPU time" in format_summary(summary)


def _hold_run(late, overrun="hold", max_held=1):
    override = (
        f"{{predictor: {{deadline: true, overrun: {overrun}, max_held_ticks: {max_held}}}, "
        "duration: 0.03}"
    )
    return _late_run(override, late=frozenset(late))


def test_with_hold_one_overrun_holds_and_two_in_a_row_brake():
    """predictor.overrun: hold: one late tick keeps the previous d̂ (lowered: far above ε at
    rest), the second in a row fires, a false stop (its own d̂ far above ε); max_held_ticks 2
    lets two hold. brake fires at the first."""
    one = _hold_run({11})
    assert one["trigger_time_s"] is None and one["held_ticks"] == 1
    assert one["tick_overruns"] == 1 and not one["stopped_by_overrun"]
    two = _hold_run({11, 12})
    assert two["trigger_time_s"] == pytest.approx(0.010) and two["held_ticks"] == 1
    assert two["stopped_by_overrun"] and two["false_stop_by_overrun"]
    assert two["own_distance_at_trigger_m"] > two["threshold_m"]
    text = format_summary(two)
    assert "an overrun holds the previous d̂, lowered, for at most 1 tick(s), 1 held" in text
    assert "this stop was an overrun's, a false stop: its own d̂" in text
    held_two = _hold_run({11, 12}, max_held=2)
    assert held_two["trigger_time_s"] is None and held_two["held_ticks"] == 2
    brake = _hold_run({11}, overrun="brake")
    assert brake["trigger_time_s"] == pytest.approx(0.009) and brake["false_stop_by_overrun"]
    assert brake["held_ticks"] == 0
    assert "an overrun fires the trigger; this stop was an overrun's" in format_summary(brake)


def test_a_braking_limit_below_gravity_takes_tau_max_there_and_is_warned(sphere):
    """limit_scale 0.05 cannot hold the LWR's shoulder up. Held to it, the arm sank while it
    braked, into ε (0.033 m against 0.050 m); now the joints whose weight the scaled limit
    cannot hold take τ_max (BrakingLaw.torque_limit), the prediction knows it, and the arm
    stops outside ε. The summary says so, naming the joint."""
    weak = _run_sphere("braking: {limit_scale: 0.05}", "predictor: {name: constant_inertia}")
    s, w = sphere.summary, weak.summary
    assert 0.0 < s["braking_gravity_ratio"] < 1.0
    assert not [c for c in _codes(s) if c.startswith("gravity")]
    assert w["braking_gravity_ratio"] > 1.0 and w["braking_gravity_joint"] == "lwr_a2"
    assert 0.0 < w["effort_gravity_ratio"] < 1.0  # τ_max holds it
    assert "gravity_beyond_limit_scale" in _codes(w)
    assert "× braking.limit_scale·τ_max on joint lwr_a2" in format_summary(w)
    assert w["min_distance_m"] > weak.scenario.threshold


# The arm lowered towards a sphere below it, from a pose where its shoulder carries nearly all
# 0.32·τ_max with the model's 1.5 kg, and more with the true 2.7 kg (1.20× at the range's end).
SINKING = """
name: sinking
robot: {model: package://drake_brake_models/lwr4plus_drive.urdf}
scene: {obstacles: [!Sphere {name: sphere, center: [-0.83, 0.0, 0.45], radius: 0.1}]}
motion:
  initial: [0.0, 1.25, 0.0, 0.5, 0.0, 0.5, 0.0]
  waypoints: [[0.0, 1.8, 0.0, 0.5, 0.0, 0.5, 0.0]]
  durations: [3.0]
braking: {controller: simultaneous, smoothing: oscillation_check, limit_scale: 0.32}
predictor: {name: varying_inertia, step: 0.01}
threshold: 0.05
duration: 1.6
truth: {payload: {mass: 2.7, com: [0.0, 0.0, 0.05], inertia: [0.002, 0.002, 0.002]}}
known: {payload_mass: [0.0, 3.0]}
"""


def test_a_declared_payload_the_scaled_limit_cannot_hold_is_braked_and_held():
    """2.7 kg of a declared [0, 3] kg at limit_scale 0.32: the model's shoulder needs 0.98 of
    the scaled limit, the true arm more. Held to the scaled limit, the trigger fired at once
    and the arm fell through the sphere (−0.115 m); with τ_max on the shoulder it brakes
    before ε and stays there."""
    r = run(load_scenario(text=SINKING))
    s = r.summary
    assert s["braking_gravity_ratio"] > 1.0 > s["effort_gravity_ratio"]
    assert s["braking_gravity_joint"] == "lwr_a2"
    assert not s["collided"] and s["min_distance_m"] > 0.9 * r.scenario.threshold
    assert s["trigger_time_s"] > 0.5 and s["hold_time_s"] is not None
    assert s["drift_after_hold_m"] < 1e-3


def _codes(summary: dict) -> list[str]:
    return [x["code"] for x in summary["warnings"]]


@pytest.mark.parametrize(
    "name, override",
    [("sphere", ""), ("plane", "predictor: {name: varying_inertia}")],
)
@pytest.mark.slow
def test_compiled_kernels_decide_as_python(name, override):
    """scenario.compiled (the default) against compiled: false, the Python reference: the same
    trigger tick, distances to rounding, and the summary says which path ran."""
    runs = {}
    for compiled in (True, False):
        scenario = load_scenario(name, override=override)
        scenario.compiled = compiled
        runs[compiled] = run(scenario).summary
    fast, python = runs[True], runs[False]
    assert fast["kernels"]["predictor"] == "compiled"
    assert python["kernels"] == {"predictor": "python", "braking_controller": "python"}
    assert fast["trigger_time_s"] == python["trigger_time_s"]
    for key in ("min_distance_m", "final_distance_m", "predicted_distance_at_trigger_m"):
        assert fast[key] == pytest.approx(python[key], abs=1e-9), key


def test_a_run_keeps_what_was_built_before_it_out_of_the_collectors_passes():
    """runner.frozen_heap: frozen within (gc.freeze), given back after, and a freeze made
    before it is left as it was."""
    import gc

    from drake_brake.runner import frozen_heap

    assert gc.get_freeze_count() == 0
    with frozen_heap():
        assert gc.get_freeze_count() > 0
    assert gc.get_freeze_count() == 0
    gc.freeze()
    try:
        with frozen_heap():
            pass
        assert gc.get_freeze_count() > 0
    finally:
        gc.unfreeze()
