"""``qpath bench``: rows checked against the referee, summary, resume, workers, errors, progress."""

from __future__ import annotations

import io
import json
import math
import os

import pytest

from qpath import bench
from qpath.bench import (
    ROW_FIELDS,
    deterministic,
    matches_scen,
    read_rows,
    row_key,
    run_bench,
    sample_indices,
    scenario_seed,
    summarize,
)
from qpath.errors import InputError
from qpath.maps import load_scenarios
from qpath.plan import path_cost

from .conftest import bench_main, movingai_file


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = bench_main(*argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def den201d() -> str:
    return str(movingai_file("den201d.map.scen"))


@pytest.fixture(scope="module")
def arena() -> str:
    return str(movingai_file("arena.map.scen"))


# --- pieces ---------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("cost", "optimal", "expected"),
    [
        (9.414213562373096, 9.41421, True),  # 6 significant digits in the DAO files
        (1000.0042, 1000.0, True),  # 1e-3 relative
        (2.005, 2.0, True),  # 0.006 absolute on short paths
        (2.01, 2.0, False),
        (7.0, 6.65685, False),  # a straight move in place of a diagonal
    ],
    ids=["six-digits", "relative", "absolute", "too-long", "diagonal-vs-straight"],
)
def test_matches_scen_uses_the_scen_precision(cost, optimal, expected):
    assert matches_scen(cost, optimal) is expected


def test_sample_takes_the_middle_of_equal_slices_deterministically():
    assert sample_indices(10, 5) == [1, 3, 5, 7, 9]
    assert sample_indices(1000, 3) == [166, 500, 833]
    assert sample_indices(7, 50) == list(range(7))
    assert sample_indices(7, None) == list(range(7))


def test_scenario_seed_depends_only_on_run_seed_and_index():
    assert scenario_seed(0, 5) == scenario_seed(0, 5)
    assert len({scenario_seed(s, i) for s in range(3) for i in range(50)}) == 150
    assert 0 <= scenario_seed(123, 4) < 2**32


def test_summary_medians_percentiles_and_time_ratio():
    def row(index, episodes, seconds, optimal=True, reason=None):
        return {
            "map": "m",
            "solver": "dyna",
            "index": index,
            "optimal": optimal,
            "reason": reason,
            "episodes": episodes,
            "env_steps": 10 * episodes,
            "referee_moves": 5,
            "seconds": seconds,
            "referee_seconds": 0.5,
            "referee_warm_seconds": 0.25,
        }

    rows = [row(0, 1, 1.0), row(1, 3, 2.0), row(2, 5, 4.0, False, "time_limit")]
    (entry,) = summarize(rows)
    assert entry["scenarios"] == 3 and entry["optimal"] == 2
    assert entry["optimal_rate"] == pytest.approx(2 / 3)
    assert entry["reasons"] == {"time_limit": 1}
    assert entry["episodes_median"] == 3 and entry["episodes_p95"] == pytest.approx(4.8)
    assert entry["env_steps_per_path_step"] == pytest.approx(6.0)
    assert entry["seconds_median"] == 2.0 and entry["referee_seconds"] == 0.5
    assert entry["time_ratio"] == pytest.approx(4.0)
    assert entry["time_ratio_warm"] == pytest.approx(8.0)


# --- rows -----------------------------------------------------------------------------------------
def test_referee_rows_match_the_scen_file(den201d):
    result = run_bench([den201d], solvers=["referee"], sample=12, workers=1)
    assert len(result.rows) == 12
    for row in result.rows:
        assert set(row) == set(ROW_FIELDS)
        assert row["optimal"] and row["reason"] is None and row["stop_reason"] == "exact"
        assert row["cost"] == row["referee_cost"]
        assert matches_scen(row["cost"], row["scen_optimal"])
        assert row["map"] == "den201d" and row["episodes"] == 0
    _, scenarios = load_scenarios(den201d)
    assert [r["index"] for r in result.rows] == sample_indices(len(scenarios), 12)


def test_learner_rows_are_checked_against_the_referee(den201d):
    result = run_bench([den201d], solvers=["referee", "dyna"], sample=6, seed=3, workers=1)
    learner = [r for r in result.rows if r["solver"] == "dyna"]
    assert len(learner) == 6
    for row in learner:
        assert row["optimal"], row
        assert row["episodes"] >= 1 and row["env_steps"] >= row["referee_moves"]
        assert row["path_moves"] == row["referee_moves"]
        assert math.isclose(row["cost"], row["referee_cost"], rel_tol=1e-9)
        assert row["solver_seed"] == scenario_seed(3, row["index"])
        assert row["seconds"] > 0 and row["referee_seconds"] > 0
    by_map = {(s["map"], s["solver"]): s for s in result.summary}
    assert by_map["den201d", "dyna"]["optimal_rate"] == 1.0
    assert by_map["den201d", "dyna"]["time_ratio"] > 0


def test_a_longer_path_is_suboptimal_and_an_illegal_one_invalid(den201d, monkeypatch):
    from qpath.learn import train

    def detour(grid, task):
        result = train(grid, learner="dyna", seed=0)
        path = [*result.path, result.path[-2], result.path[-1]]
        return _Fake(path, path_cost(path), True)

    monkeypatch.setattr(bench.worker, "_train", detour)
    (row,) = run_bench([den201d], solvers=["dyna"], sample=1, workers=1).rows
    assert not row["optimal"] and row["reason"] == "suboptimal"

    def teleport(grid, task):
        return _Fake([task.start, task.goal], 1.0, True)

    monkeypatch.setattr(bench.worker, "_train", teleport)
    (row,) = run_bench([den201d], solvers=["dyna"], sample=1, workers=1).rows
    assert not row["optimal"] and row["reason"] == "invalid_path"


class _Fake:
    def __init__(self, path, cost, reached, stop_reason="converged"):
        self.path, self.cost, self.reached_goal = path, cost, reached
        self.stop_reason, self.episodes, self.env_steps = stop_reason, 1, len(path)


def test_a_failing_scenario_is_a_row_with_its_reason(den201d, monkeypatch):
    calls = []

    def flaky(grid, task):
        calls.append(task.index)
        if len(calls) == 1:
            raise RuntimeError("kernel exploded")
        return _Fake([task.start], 0.0, False, stop_reason="time_limit")

    monkeypatch.setattr(bench.worker, "_train", flaky)
    rows = run_bench([den201d], solvers=["dyna"], sample=2, workers=1).rows
    assert [r["reason"] for r in rows] == ["error: RuntimeError: kernel exploded", "time_limit"]
    assert rows[0]["stop_reason"] == "error" and rows[0]["cost"] is None
    assert not any(r["optimal"] for r in rows)


def test_a_solver_that_overruns_its_time_limit_is_stopped_and_a_row(den201d, monkeypatch):
    def stall(grid, task):
        while True:
            pass

    monkeypatch.setattr(bench.worker, "_train", stall)
    monkeypatch.setattr(bench.worker, "_hard_limit", lambda time_limit: 0.05)
    (row,) = run_bench([den201d], solvers=["dyna"], sample=1, workers=1, time_limit=0.01).rows
    assert row["reason"] == "time_limit" and row["stop_reason"] == "time_limit"
    assert 0.05 <= row["seconds"] < 5 and row["time_limit"] == 0.01


class _KillsItsWorker:
    """Unpickled in a pool worker, it ends that process at once (as a segfault would)."""

    def __reduce__(self):
        return (os._exit, (3,))


def test_a_scenario_whose_worker_dies_is_a_row_and_spares_the_others(den201d):
    (chunk,) = bench.make_tasks([den201d], ["referee"], sample=2)
    good, doomed = chunk.tasks
    rows = list(
        bench.backends.run_local([(chunk.blocked, [good]), (_KillsItsWorker(), [doomed])], 2)
    )
    by_index = {row["index"]: row for row in rows}
    assert len(rows) == 2 and set(by_index) == {good.index, doomed.index}
    assert by_index[good.index]["optimal"]
    assert by_index[doomed.index]["reason"] == "worker_died"


def test_two_workers_give_the_same_rows_as_one(den201d, arena):
    args = ([den201d, arena],)
    opts = {"solvers": ["referee", "dyna"], "sample": 5, "seed": 7}
    one = run_bench(*args, workers=1, **opts)
    two = run_bench(*args, workers=2, **opts)
    assert [deterministic(r) for r in two.rows] == [deterministic(r) for r in one.rows]
    assert [deterministic(s) for s in two.summary] == [deterministic(s) for s in one.summary]
    assert len(one.rows) == 20 and all(r["optimal"] for r in one.rows)


# --- the output file and resuming -----------------------------------------------------------------
@pytest.mark.parametrize("suffix", [".jsonl", ".csv"])
def test_out_file_holds_every_row_exactly(den201d, tmp_path, suffix):
    out = tmp_path / f"rows{suffix}"
    result = run_bench([den201d], solvers=["referee", "dyna"], sample=4, workers=1, out=out)
    stored = read_rows(out)
    assert sorted(stored, key=row_key) == sorted(result.rows, key=row_key)  # timings too


@pytest.mark.parametrize("suffix", [".jsonl", ".csv"])
def test_resume_skips_done_rows_and_redoes_a_cut_last_line(den201d, tmp_path, suffix):
    out = tmp_path / f"rows{suffix}"
    opts = {"solvers": ["referee", "dyna"], "sample": 5, "workers": 1}
    full = run_bench([den201d], **opts)
    run_bench([den201d], **{**opts, "sample": 3}, out=out)  # 3 of the 5 scenarios are shared
    text = out.read_text()
    out.write_text(text[: len(text) - 25])  # a kill in the middle of writing the last row
    resumed = run_bench([den201d], **opts, out=out)
    assert 0 < resumed.resumed < len(full.rows)
    assert [deterministic(r) for r in resumed.rows] == [deterministic(r) for r in full.rows]
    assert [deterministic(s) for s in resumed.summary] == [deterministic(s) for s in full.summary]
    stored = read_rows(out)
    keys = [row_key(r) for r in stored]
    assert len(keys) == len(set(keys)), "a row is doubled"
    assert {row_key(r) for r in full.rows} <= set(keys)
    again = run_bench([den201d], **opts, out=out)
    assert again.resumed == len(full.rows) and len(read_rows(out)) == len(stored)


@pytest.mark.parametrize("suffix", [".jsonl", ".csv"])
def test_resume_with_another_time_limit_is_refused_and_keeps_the_file(
    capsys, den201d, tmp_path, suffix
):
    out = tmp_path / f"rows{suffix}"
    run_bench([den201d], solvers=["referee", "dyna"], sample=2, workers=1, out=out)
    before = out.read_bytes()
    limit = ("--sample", "2", "--time-limit", "7", "--out", str(out))
    code, stdout, err = run(capsys, den201d, "--solver", "dyna", *limit)
    assert code == 2 and stdout == ""
    assert f"{out}: its row for den201d" in err and "--time-limit 7" in err, err
    assert out.read_bytes() == before
    # the referee has no time limit: its rows resume whatever the learners' limit
    code, stdout, err = run(capsys, den201d, "--solver", "referee", *limit)
    assert code == 0 and "2 from" in stdout, err


def test_out_of_another_kind_is_refused(den201d, tmp_path):
    out = tmp_path / "other.csv"
    out.write_text("a,b,c\n1,2,3\n")
    with pytest.raises(InputError, match="columns"):
        run_bench([den201d], solvers=["referee"], sample=1, workers=1, out=out)


# --- the command ----------------------------------------------------------------------------------
def test_bench_command_prints_a_summary_table(capsys, den201d):
    code, out, err = run(capsys, den201d, "--solver", "referee", "dyna", "--sample", "3")
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0].split()[:4] == ["map", "solver", "rows", "optimal"]
    assert any(line.startswith("den201d") and "dyna" in line for line in lines)
    assert "6 rows" in out and "6 optimal" in out
    assert "\rbench" not in err  # no progress bar off a terminal


def test_scenario_files_after_the_solver_names_are_scenario_files(capsys, den201d):
    code, out, err = run(capsys, "--solver", "referee", "dyna", den201d, "--sample", "2")
    assert code == 0, err
    assert "4 rows" in out and "4 optimal" in out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--solver", "referee"], "the following arguments are required: SCEN"),
        (["--solver", "{scen}"], "--solver needs a solver name before"),
    ],
    ids=["no-scen", "no-solver-name"],
)
def test_bench_without_a_scenario_file_or_a_solver_name_is_a_usage_error(
    capsys, den201d, argv, message
):
    code, out, err = run(capsys, *[a.format(scen=den201d) for a in argv])
    assert code == 2 and out == ""
    assert message in err, err


def test_bench_json_has_rows_and_summary(capsys, den201d):
    code, out, err = run(capsys, den201d, "--solver", "referee", "--sample", "2", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert {"rows", "summary", "settings", "resumed"} <= data.keys()
    assert len(data["rows"]) == 2 and set(data["rows"][0]) == set(ROW_FIELDS)
    assert data["summary"][0]["map"] == "den201d" and data["summary"][0]["optimal_rate"] == 1.0
    assert data["settings"]["sample"] == 2 and data["settings"]["solvers"] == ["referee"]


def test_bench_command_exits_1_when_a_row_is_not_optimal(capsys, den201d, monkeypatch):
    monkeypatch.setattr(bench.worker, "_train", lambda grid, task: _Fake([task.start], 0.0, False))
    code, out, _ = run(capsys, den201d, "--solver", "dyna", "--sample", "2", "--workers", "1")
    assert code == 1
    assert "not optimal (2)" in out and "not_reached" in out


def test_progress_bar_is_drawn_on_a_terminal_only(capsys, den201d, monkeypatch):
    class Terminal(io.StringIO):
        def isatty(self):
            return True

    terminal = Terminal()
    monkeypatch.setattr("sys.stderr", terminal)
    code = bench_main(den201d, "--solver", "referee", "--sample", "3", "--workers", "1")
    assert code == 0
    drawn = terminal.getvalue()
    assert "\rbench:" in drawn and "3/3" in drawn and "0 not optimal" in drawn
    assert drawn.endswith("\n")
    pipe = io.StringIO()
    monkeypatch.setattr("sys.stderr", pipe)
    assert bench_main(den201d, "--solver", "referee", "--sample", "3", "--workers", "1") == 0
    assert pipe.getvalue() == ""


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["missing.map.scen"], "no such scenario file"),
        (["{scen}", "--solver", "sarsa"], "unknown solver 'sarsa'"),
        (["{scen}", "--sample", "0"], "--sample must be at least 1"),
        (["{scen}", "--workers", "0"], "--workers must be at least 1"),
        (["{scen}", "--time-limit", "0"], "--time-limit must be a positive number"),
        (["{scen}", "--seed", "-1"], "--seed must be a whole number >= 0"),
        (["{scen}", "--out", "rows.txt"], "use a .csv or a .jsonl"),
        (["{scen}", "--ray-address", "auto"], "--ray-address needs --backend ray"),
    ],
    ids=["missing-scen", "bad-solver", "sample-0", "workers-0", "time-0", "seed", "out", "ray"],
)
def test_bad_input_is_a_one_line_error(capsys, den201d, tmp_path, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, *[a.format(scen=den201d) for a in args])
    assert code == 2
    assert message in err and len(err.strip().splitlines()) == 1, err
    assert out == ""
    assert not (tmp_path / "rows.txt").exists()
