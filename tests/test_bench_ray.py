"""``qpath bench --backend ray`` on a local Ray instance gives the local backend's rows."""

from __future__ import annotations

import json

import pytest

from qpath.bench import deterministic, read_rows, run_bench

from .conftest import bench_main, movingai_file

pytest.importorskip("ray", reason="the Ray backend needs ray (pip install 'qpath[ray]')")


def test_ray_backend_gives_the_same_rows_as_the_local_one(capsys, tmp_path):
    scens = [str(movingai_file("den201d.map.scen")), str(movingai_file("arena.map.scen"))]
    out = tmp_path / "rows.csv"
    local = run_bench(scens, solvers=["referee", "dyna"], sample=3, seed=2, workers=1)
    options = ["--solver", "referee", "dyna", "--sample", "3", "--seed", "2"]
    code = bench_main(
        *scens, *options, "--backend", "ray", "--workers", "2", "--out", str(out), "--json"
    )
    captured = capsys.readouterr()
    assert code == 0, captured.err
    data = json.loads(captured.out)
    assert data["settings"]["backend"] == "ray"
    assert [deterministic(r) for r in data["rows"]] == [deterministic(r) for r in local.rows]
    assert [deterministic(s) for s in data["summary"]] == [deterministic(s) for s in local.summary]
    assert len(read_rows(out)) == len(local.rows) == 12
