"""Campaigns: serial and Dask give the same runs, a resumed campaign runs only what is missing,
scenarios that do not collide unguarded are left out, reproducers reproduce, bad flags exit 2."""

import json
import shutil

import pytest

from drake_brake.campaign import driver
from drake_brake.campaign.driver import NOT_CONFIRMED, CampaignSpec, run_campaign
from drake_brake.campaign.execute import DaskBackend, SerialBackend
from drake_brake.campaign.files import reproducer_text, write_reproducers
from drake_brake.campaign.generate import GeneratorParams
from drake_brake.campaign.grid import Combination, make_grid
from drake_brake.campaign.store import RUNS_FILE, RunStore, run_key, without_wall_times
from drake_brake.campaign.table import combination_rows, format_table
from drake_brake.commands import cli
from drake_brake.errors import DrakeBrakeError
from drake_brake.runner import run
from drake_brake.scenario import load_scenario, scenario_to_yaml

# Short motions (at most 0.4 rad a segment) and a short tail: a run takes about a second.
PARAMS = GeneratorParams(seed=5, max_step=0.4, tail=0.2)
GRID = make_grid(
    controllers=[("simultaneous", "oscillation_check")],
    predictors=["varying_inertia"],
    imperfections=["perfect"],
)


def _spec(n: int = 2) -> CampaignSpec:
    text = scenario_to_yaml(load_scenario())
    return CampaignSpec(template_text=text, n=n, params=PARAMS, combinations=GRID)


def _records(folder) -> dict:
    lines = (folder / RUNS_FILE).read_text().splitlines()
    records = [without_wall_times(json.loads(line)) for line in lines]
    keys = [run_key(r) for r in records]
    assert len(set(keys)) == len(keys)  # no run twice
    return dict(zip(keys, records, strict=True))


class Counting(SerialBackend):
    """A serial backend that counts the simulations it runs."""

    def __init__(self):
        self.runs = 0

    def run(self, tasks, handle):
        def counted(task, result):
            self.runs += task.tag[0] == "run"
            return handle(task, result)

        super().run(tasks, counted)


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    folder = tmp_path_factory.mktemp("serial")
    spec = _spec()
    backend = Counting()
    result = run_campaign(spec, RunStore(folder, campaign=spec.campaign_id()), backend)
    return folder, result, backend.runs


def test_a_serial_campaign_confirms_and_runs_the_grid(serial):
    folder, result, runs = serial
    assert result.confirmed == [0, 1]  # both kept scenarios collide unguarded
    records = _records(folder)
    assert runs == len(records) == 2 * (1 + len(GRID))
    for r in records.values():
        assert r["error"] is None
        assert r["collided"] is (not r["guarded"])  # unguarded collides, guarded does not
        if r["guarded"]:
            assert r["braked"] and r["final_minus_epsilon_m"] > -0.005
        assert r["warnings"] == []  # a pairing that is no baseline, within its bounds
    rows = combination_rows(result.records, GRID, result.confirmed)
    assert [(row["runs"], row["collisions"]) for row in rows] == [(2, 2), (2, 0)]
    assert [row["warnings"] for row in rows] == [{}, {}]


@pytest.mark.slow
def test_a_two_worker_local_cluster_gives_the_serial_results(serial, tmp_path):
    from distributed import Client, LocalCluster

    spec = _spec()
    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        backend = DaskBackend(client)
        assert backend.name == "dask (2 workers)"
        run_campaign(spec, RunStore(tmp_path, campaign=spec.campaign_id()), backend)
    _assert_same_records(_records(tmp_path), _records(serial[0]))


def _assert_same_records(got: dict, expected: dict) -> None:
    """The same runs with the same fields; numbers to 1e-12 relative. The serial run's
    distances differ from fresh workers' in the 17th digit once the serial process has made a
    coal.distance call (tests/test_anchors.py's box world, run first; a bare cylinder–box
    coal.distance in a test of its own does the same, importing coal does not): coal changes
    some process state that moves the last bit; every decision and figure is the same."""
    assert got.keys() == expected.keys()
    for key, record in got.items():
        assert record.keys() == expected[key].keys()
        for field, value in record.items():
            if isinstance(value, float):
                assert value == pytest.approx(
                    expected[key][field], rel=1e-12, abs=1e-15, nan_ok=True
                ), field
            else:
                assert value == expected[key][field], field


def test_a_resumed_campaign_runs_only_the_missing_runs(serial, tmp_path):
    lines = (serial[0] / RUNS_FILE).read_text().splitlines(keepends=True)
    k = 2
    # Killed while writing line k + 1: k complete lines and half of the next.
    (tmp_path / RUNS_FILE).write_text("".join(lines[:k]) + lines[k][: len(lines[k]) // 2])
    spec, backend = _spec(), Counting()
    result = run_campaign(spec, RunStore(tmp_path, campaign=spec.campaign_id()), backend)
    assert backend.runs == len(lines) - k
    assert result.resumed == k
    assert _records(tmp_path) == _records(serial[0])
    # Run once more: nothing left to do.
    again = Counting()
    run_campaign(spec, RunStore(tmp_path, campaign=spec.campaign_id()), again)
    assert again.runs == 0


def test_another_campaigns_runs_are_refused(serial, tmp_path):
    shutil.copy(serial[0] / RUNS_FILE, tmp_path / RUNS_FILE)
    other = CampaignSpec(
        template_text=_spec().template_text, n=2, params=GeneratorParams(seed=6), combinations=GRID
    )
    with pytest.raises(DrakeBrakeError, match="--out: .* holds runs of campaign"):
        RunStore(tmp_path, campaign=other.campaign_id()).load()


def test_a_scenario_that_does_not_collide_unguarded_is_left_out(monkeypatch, tmp_path):
    def fake_run(text, override):
        return {"error": None, "collided": "braking_enabled: false" not in override}

    monkeypatch.setattr(driver, "run_task", fake_run)
    spec, backend = _spec(n=1), Counting()
    result = run_campaign(spec, RunStore(tmp_path, campaign=spec.campaign_id()), backend)
    assert result.confirmed == [] and result.not_confirmed == {0: NOT_CONFIRMED}
    assert backend.runs == 1  # the unguarded confirmation only, no guarded run
    assert result.drawn_dropped()[1][NOT_CONFIRMED] == 1


def test_a_reproducer_reproduces(serial, tmp_path):
    folder, result, _ = serial
    record = next(r for r in result.records if not r["guarded"] and r["index"] == 0)
    text = result.generated[0].text
    unguarded = Combination(guarded=False)
    path = tmp_path / "r.yaml"
    path.write_text(reproducer_text({**record, "campaign": "x"}, text, unguarded.override()))
    summary = run(load_scenario(path)).summary
    assert summary["collided"] is True is record["collided"]
    assert summary["min_distance_m"] == pytest.approx(record["min_distance_m"], abs=1e-9)
    # Written for guarded collisions and errors only.
    guarded = next(r for r in result.records if r["guarded"])
    hit = {**guarded, "collided": True}
    failed = {**guarded, "index": 1, "error": "RuntimeError: boom"}
    written = write_reproducers(tmp_path, [record, guarded, hit, failed], {0: text, 1: text}, GRID)
    assert sorted(p.name for p in written) == [
        "0000_simultaneous_oscillation_check_varying_inertia_perfect.yaml",
        "0001_simultaneous_oscillation_check_varying_inertia_perfect.yaml",
    ]
    assert load_scenario(written[0]).braking_enabled is True


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--n", "0"], "--n: must be an integer in [1, 100000], got 0"),
        (["--n", "many"], "--n: must be an integer in [1, 100000], got 'many'"),
        (["--seed", "-1"], "--seed: must be an integer in [0, 4294967295], got -1"),
        (["--speed-fraction", "1.5"], "--speed-fraction: must be a number in (0, 1], got '1.5'"),
        (["--controllers", "brake_hard"], "--controllers: unknown controller 'brake_hard'"),
        (["--controllers", "simultaneous/wobble"], "--controllers: unknown smoothing 'wobble'"),
        (["--controllers", "simultaneous,,hypercube"], "--controllers: entry 2 of"),
        (["--predictors", "oracle"], "--predictors: unknown 'oracle'; allowed: constant_inertia"),
        (["--imperfections", "perfect,perfect"], "--imperfections: a name is given twice"),
        (["--imperfections", "rain"], "--imperfections: unknown 'rain'; allowed: perfect"),
        (["--workers", "0"], "--workers: must be an integer in [1, 1024], got 0"),
        (["--serial", "--workers", "2"], "--serial and --workers: give at most one of them"),
        (["--scheduler", " "], "--scheduler: must be an address"),
        (["--out", ""], "--out: must be a path, got ''"),
        (["--template", "nowhere"], "scenario: no such file 'nowhere'"),
    ],
)
def test_bad_flags_exit_2_naming_the_flag_and_write_nothing(argv, message, capsys, tmp_path):
    out = tmp_path / "out"
    args = ["campaign", *argv] if "--out" in argv else ["campaign", *argv, "--out", str(out)]
    assert cli.main(args) == 2
    err = capsys.readouterr().err
    assert f"error: {message}" in err
    assert list(tmp_path.iterdir()) == []


def test_another_campaigns_out_exits_2_and_writes_nothing(serial, tmp_path, capsys):
    shutil.copy(serial[0] / RUNS_FILE, tmp_path / RUNS_FILE)
    before = (tmp_path / RUNS_FILE).read_bytes()
    assert cli.main(["campaign", "--n", "1", "--serial", "--out", str(tmp_path)]) == 2
    assert "holds runs of campaign" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == [RUNS_FILE]
    assert (tmp_path / RUNS_FILE).read_bytes() == before


def test_a_run_that_raises_is_recorded_with_its_error_and_counted(serial):
    from drake_brake.campaign.tasks import run_task

    record = run_task(serial[1].generated[0].text, "threshold: -1.0")
    assert record["error"].endswith("DrakeBrakeError: threshold (ε) must be ≥ 0 m, got -1.0")
    failed = {"index": 0, "combination": GRID[0].label, "guarded": True, **record}
    rows = combination_rows([failed], GRID, confirmed=[0])
    assert (rows[1]["runs"], rows[1]["errors"], rows[1]["collisions"]) == (1, 1, 0)
    assert combination_rows([failed], GRID, confirmed=[])[1]["runs"] == 0  # not confirmed


def test_a_rows_warnings_are_the_runs_and_the_table_counts_them(serial):
    from drake_brake.campaign.tasks import run_task

    text = serial[1].generated[0].text
    override = "{braking: {controller: hypercube}, predictor: {name: constant_inertia}}"
    record = run_task(text, override)
    summary = run(load_scenario(text=text, override=override)).summary
    assert record["warnings"] == summary["warnings"]
    assert [w["code"] for w in record["warnings"]] == ["baseline_pairing"]
    assert record["baseline_prediction"] is True
    rows = combination_rows(
        [{"index": 0, "combination": GRID[0].label, "guarded": True, **record}] * 2,
        GRID,
        confirmed=[0],
    )
    assert rows[1]["warnings"] == {"baseline_pairing": 2}
    assert "baseline_pairing (2)" in format_table(rows)
