"""Policy files: round trip, refusal for another map, refusal of corrupt files."""

from __future__ import annotations

import io
import json
import zipfile

import numpy as np
import pytest

from qpath.errors import PolicyError
from qpath.grid import Grid
from qpath.learn import train
from qpath.learn.policy import FORMAT_VERSION, load_policy, save_policy


@pytest.fixture
def grid() -> Grid:
    blocked = np.zeros((10, 10), dtype=bool)
    blocked[2:6, 2] = True
    return Grid(blocked, start=(3, 0), goal=(3, 9))


@pytest.fixture(params=["dyna", "q"])
def trained(request, grid):
    return train(grid, learner=request.param, metric="octile")


def test_policy_round_trip_keeps_table_map_and_settings(tmp_path, grid, trained):
    path = tmp_path / "policy.npz"
    save_policy(path, trained, grid)
    policy = load_policy(path, grid)
    assert np.array_equal(policy.q_table, trained.q_table)
    assert policy.fingerprint == grid.fingerprint()
    assert policy.shape == grid.shape
    assert (policy.start, policy.goal) == (grid.start, grid.goal)
    assert policy.grid == grid
    assert (policy.metric, policy.corner_cutting) == ("octile", False)
    assert policy.learner == trained.learner
    assert policy.settings == json.loads(json.dumps(trained.settings))
    assert policy.format_version == FORMAT_VERSION
    assert policy.greedy_path(grid).nodes == trained.nodes
    assert sorted(p.name for p in tmp_path.iterdir()) == ["policy.npz"]  # no temp file left


def test_loading_without_a_grid_skips_the_map_check(tmp_path, grid, trained):
    path = tmp_path / "p.npz"
    save_policy(path, trained, grid)
    policy = load_policy(path)
    assert policy.shape == (10, 10) and policy.grid == grid
    assert policy.greedy_path(policy.grid).nodes == trained.nodes


def test_policy_for_another_map_raises_policy_error(tmp_path, grid, trained):
    path = tmp_path / "p.npz"
    save_policy(path, trained, grid)
    other = grid.replace(blocked=np.zeros((10, 10), dtype=bool))
    with pytest.raises(PolicyError, match="another map"):
        load_policy(path, other)
    with pytest.raises(PolicyError, match="8x8"):
        load_policy(path, Grid.empty(8, 8, start=(0, 0), goal=(7, 7)))
    with pytest.raises(PolicyError, match="goal"):
        load_policy(path, grid.replace(goal=(0, 9)))
    with pytest.raises(PolicyError, match="blocked"):
        load_policy(
            path,
            grid.replace(blocked=grid.blocked | (np.arange(100) == 39).reshape(10, 10), goal=None),
        )


def test_saving_a_table_for_another_map_is_refused(tmp_path, trained):
    with pytest.raises(PolicyError, match="shape"):
        save_policy(tmp_path / "p.npz", trained, Grid.empty(4, 4, start=(0, 0), goal=(3, 3)))


def _npz_bytes(**arrays) -> bytes:
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


def _fields(tmp_path, grid, trained) -> dict:
    path = tmp_path / "good.npz"
    save_policy(path, trained, grid)
    with np.load(path, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}


@pytest.mark.parametrize(
    "damage",
    [
        "missing",
        "text",
        "empty",
        "truncated",
        "not-npz-zip",
        "pickled-object",
        "missing-field",
        "bad-version",
        "bad-q-shape",
        "nan-q",
        "bad-metric",
        "bad-settings-json",
        "start-outside",
        "map-not-matching-fingerprint",
        "bad-blocked-shape",
    ],
)
def test_corrupt_or_missing_policy_file_raises_policy_error_naming_the_file(
    tmp_path, grid, trained, damage
):
    path = tmp_path / f"{damage}.npz"
    fields = _fields(tmp_path, grid, trained)
    good = (tmp_path / "good.npz").read_bytes()
    if damage == "text":
        path.write_text("hello, I am not a policy\n")
    elif damage == "empty":
        path.write_bytes(b"")
    elif damage == "truncated":
        path.write_bytes(good[: len(good) // 2])
    elif damage == "not-npz-zip":
        buffer = io.BytesIO()
        with zipfile.ZipFile(buffer, "w") as zf:
            zf.writestr("readme.txt", "zip but not npz")
        path.write_bytes(buffer.getvalue())
    elif damage == "pickled-object":
        fields["settings"] = np.array([{"a": 1}], dtype=object)
        path.write_bytes(_npz_bytes(**fields))
    elif damage == "missing-field":
        del fields["fingerprint"]
        path.write_bytes(_npz_bytes(**fields))
    elif damage == "bad-version":
        fields["format_version"] = np.array(99)
        path.write_bytes(_npz_bytes(**fields))
    elif damage == "bad-q-shape":
        fields["q_table"] = np.zeros((5, 8))
        path.write_bytes(_npz_bytes(**fields))
    elif damage == "nan-q":
        fields["q_table"] = np.full_like(fields["q_table"], np.nan)
        path.write_bytes(_npz_bytes(**fields))
    elif damage == "bad-metric":
        fields["metric"] = np.array("manhattan")
        path.write_bytes(_npz_bytes(**fields))
    elif damage == "bad-settings-json":
        fields["settings"] = np.array("{not json")
        path.write_bytes(_npz_bytes(**fields))
    elif damage == "map-not-matching-fingerprint":
        fields["blocked"] = np.zeros_like(fields["blocked"])
        path.write_bytes(_npz_bytes(**fields))
    elif damage == "bad-blocked-shape":
        fields["blocked"] = np.zeros((3, 3), dtype=bool)
        path.write_bytes(_npz_bytes(**fields))
    elif damage == "start-outside":
        fields["start"] = np.array(1000)
        path.write_bytes(_npz_bytes(**fields))
    with pytest.raises(PolicyError) as info:
        load_policy(path, grid)
    assert str(path) in str(info.value)


def test_saving_over_an_existing_policy_replaces_it_atomically(tmp_path, grid, trained):
    path = tmp_path / "p.npz"
    path.write_bytes(b"old")
    save_policy(path, trained, grid)
    assert load_policy(path, grid).learner == trained.learner
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.npz"]
