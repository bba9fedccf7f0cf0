"""Demonstrations: reading them (files, JSON, inline), checking them on the map, and every
malformed one named by file, line and step, in the API and in ``qpath solve`` (exit code 2)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from qpath.cli import main
from qpath.errors import InputError
from qpath.grid import Grid
from qpath.learn import (
    DemoError,
    Demonstration,
    World,
    demo_from_cells,
    parse_demo,
    read_demo,
    train,
    train_world,
)

from .conftest import EXAMPLES

PAPER8 = str(EXAMPLES / "paper-8x8.txt")
PAPER10 = str(EXAMPLES / "paper-10x10.txt")
#: An optimal demonstration of paper-10x10 (start 30 = (3,0), goal 39 = (3,9)), around the wall.
OPTIMAL10 = [30, 20, 11, 12, 13, 24, 35, 36, 37, 38, 39]


def paper_10x10() -> Grid:
    from qpath.maps import read_map

    return read_map(PAPER10)


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def write(tmp_path, name: str, content: str):
    path = tmp_path / name
    path.write_text(content, encoding="utf-8")
    return path


# --- reading -------------------------------------------------------------------------------
def test_text_file_takes_both_cell_forms_comments_and_blank_lines(tmp_path):
    text = "# a demonstration\n30\n\n2,0   # row,col\n 1 , 1\n12\n13\n24\n35\n36\n37\n38\n3,9\n"
    demo = read_demo(write(tmp_path, "demo.txt", text), paper_10x10())
    assert isinstance(demo, Demonstration)
    assert list(demo.nodes) == OPTIMAL10
    assert demo.cells[0] == (3, 0) and demo.cells[-1] == (3, 9)
    assert demo.lines[:3] == (2, 4, 5)
    assert demo.cost("steps") == 10.0
    assert demo.transitions().tolist()[0] == [30, 0, 20]  # state, move N, next state


@pytest.mark.parametrize(
    "content",
    [
        json.dumps(OPTIMAL10),
        json.dumps([[n // 10, n % 10] for n in OPTIMAL10], indent=1),
        json.dumps([f"{n // 10},{n % 10}" for n in OPTIMAL10]),
    ],
    ids=["nodes", "pairs", "strings"],
)
def test_json_list_of_cells_in_every_form(tmp_path, content):
    demo = read_demo(write(tmp_path, "demo.json", content), paper_10x10())
    assert list(demo.nodes) == OPTIMAL10


def test_inline_cells_and_python_sequences():
    grid = paper_10x10()
    assert list(demo_from_cells("30 20 11 12 13 24 35 36 37 38 39", grid).nodes) == OPTIMAL10
    assert list(demo_from_cells("3,0 2,0 1,1 1,2 1,3 2,4 3,5 3,6 3,7 3,8 3,9", grid).nodes) == (
        OPTIMAL10
    )
    cells = [(n // 10, n % 10) for n in OPTIMAL10]
    assert list(demo_from_cells(cells, grid).nodes) == OPTIMAL10
    assert list(demo_from_cells(np.array(OPTIMAL10), grid).nodes) == OPTIMAL10


def test_a_demonstration_may_revisit_cells():
    grid = paper_10x10()
    demo = demo_from_cells([30, 31, 30, *OPTIMAL10[1:]], grid)
    assert demo.steps == len(OPTIMAL10) + 1


def test_start_and_goal_may_be_given_for_the_demonstration():
    grid = paper_10x10()
    demo = parse_demo("0,0\n0,1\n", grid, start=(0, 0), goal=(0, 1))
    assert demo.nodes == (0, 1)


def test_summary_is_json_safe():
    demo = demo_from_cells(OPTIMAL10, paper_10x10(), source="d.txt")
    data = json.loads(json.dumps(demo.summary()))
    assert data["nodes"] == OPTIMAL10 and data["source"] == "d.txt" and data["steps"] == 10


# --- malformed demonstrations: one message each, in the API and in the CLI --------------------
NOT_A_CELL = "is not a cell: give a node number like 50 or row,col like 6,2"
ILLEGAL = "is not a legal move"
APART = f"{ILLEGAL}: the cells are not neighbours"
#: (file name, content, the whole expected message after "FILE:")
BAD_DEMOS = [
    ("jump.txt", "30\n20\n11\n31\n", f"4: step 3 (1,1) -> (3,1) {APART}"),
    ("wall.txt", "30\n31\n32\n", f"3: step 2 (3,1) -> (3,2) {ILLEGAL}: (3,2) is blocked"),
    ("corner.txt", "30\n31\n21\n12\n",
     f"4: step 3 (2,1) -> (1,2) {ILLEGAL}: it cuts the corner of blocked (2,2)"
     " (corner cutting is off)"),
    ("stay.txt", "30\n30\n", f"2: step 1 (3,0) -> (3,0) {ILLEGAL}: it stays in place"),
    ("start.txt", "# comment\n20\n11\n",
     "2: the demonstration starts at (2,0), not at the start (3,0)"),
    ("end.txt", "30\n20\n11\n12\n", "4: the demonstration ends at (1,2), not at the goal (3,9)"),
    ("word.txt", "30\nnorth\n", f"2: 'north' {NOT_A_CELL}"),
    ("outside.txt", "30\n3,10\n", "2: cell (3, 10) is outside the 10x10 map"),
    ("node.txt", "30\n100\n", "2: cell node 100 is outside the map (0..99)"),
    ("comments.txt", "# only\n\n# comments\n", " the demonstration has no cells"),
    ("empty.txt", "", " empty file"),
    ("broken.json", "[30, 20,\n 11", "2: not valid JSON: Expecting ',' delimiter (column 4)"),
    ("object.json", '{"cells": [30]}', " a JSON demonstration must be one list of cells"),
    ("element.json", "[30,\n 20,\n true]", f"3: 'true' {NOT_A_CELL}"),
    ("triple.json", "[30, [2, 0, 1]]", f"1: '[2, 0, 1]' {NOT_A_CELL}"),
    ("jump.json", "[\n  30,\n  20,\n  11,\n  31\n]",
     f"5: step 3 (1,1) -> (3,1) {APART}"),
]  # fmt: skip


@pytest.mark.parametrize(("name", "content", "message"), BAD_DEMOS, ids=[c[0] for c in BAD_DEMOS])
def test_malformed_demonstration_raises_input_error_naming_line_and_step(
    tmp_path, name, content, message
):
    path = write(tmp_path, name, content)
    with pytest.raises(InputError) as caught:
        read_demo(path, paper_10x10())
    assert str(caught.value) == f"{path}:{message}"


@pytest.mark.parametrize(("name", "content", "message"), BAD_DEMOS, ids=[c[0] for c in BAD_DEMOS])
def test_malformed_demonstration_is_a_one_line_cli_error_with_exit_2(
    capsys, tmp_path, name, content, message
):
    path = write(tmp_path, name, content)
    code, out, err = run(capsys, "solve", PAPER10, "--demo", str(path))
    assert code == 2
    assert out == ""
    assert err == f"qpath: error: {path}:{message}\n"


def test_missing_demonstration_file_is_named_with_exit_2(capsys, tmp_path):
    path = tmp_path / "nope.txt"
    code, _, err = run(capsys, "solve", PAPER10, "--demo", str(path))
    assert (code, err) == (2, f"qpath: error: {path}: no such file\n")


@pytest.mark.parametrize(
    ("cells", "message"),
    [
        ("30 20 11 31", f"--demo-path: step 3 (1,1) -> (3,1) {APART}"),
        ("30 20 x", f"--demo-path: 'x' {NOT_A_CELL}"),
        ("20 30", "--demo-path: the demonstration starts at (2,0), not at the start (3,0)"),
        ("", "--demo-path: the demonstration has no cells"),
    ],
    ids=["illegal-step", "not-a-cell", "wrong-start", "empty"],
)  # fmt: skip
def test_malformed_inline_demonstration_is_a_cli_error_with_exit_2(capsys, cells, message):
    code, _, err = run(capsys, "solve", PAPER10, "--demo-path", cells)
    assert (code, err) == (2, f"qpath: error: {message}\n")


def test_the_second_of_two_inline_demonstrations_is_named_by_its_number(capsys):
    good = " ".join(map(str, OPTIMAL10))
    code, _, err = run(capsys, "solve", PAPER10, "--demo-path", good, "--demo-path", "30 32")
    assert code == 2
    assert err.startswith("qpath: error: --demo-path #2: step 1 (3,0) -> (3,2) ")


def test_corner_cutting_demonstration_is_legal_only_with_corner_cutting(tmp_path):
    grid = paper_10x10()
    cells = "30\n31\n21\n12\n13\n24\n35\n36\n37\n38\n39\n"
    with pytest.raises(DemoError, match="cuts the corner"):
        parse_demo(cells, grid)
    demo = parse_demo(cells, grid, corner_cutting=True)
    assert demo.corner_cutting
    result = train(grid, corner_cutting=True, learner="q", demos=[demo])
    assert result.converged


def test_train_checks_demonstrations_against_its_own_start_and_goal():
    grid = paper_10x10()
    demo = demo_from_cells(OPTIMAL10, grid, source="d.txt")
    with pytest.raises(DemoError, match=r"^d\.txt:.*starts at \(3,0\), not at the start \(4,0\)"):
        train(grid, start=(4, 0), demos=[demo])
    with pytest.raises(DemoError, match=r"^demos\[0\]: step 1 \(3,0\) -> \(3,2\)"):
        train(grid, demos=[[30, 32]])
    with pytest.raises(InputError, match="list of demonstrations"):
        train(grid, demos=demo)
    with pytest.raises(InputError, match="demos\\[0\\] must be"):
        train(grid, demos=[3.5])
    with pytest.raises(DemoError, match="was read for a 10x10 map"):
        train(Grid.empty(8, 8, start=(6, 2), goal=(0, 6)), demos=[demo])


def test_train_world_takes_only_demonstrations_validated_for_its_set_up():
    grid = paper_10x10()
    demo = demo_from_cells(OPTIMAL10, grid)
    world = World.from_grid(grid)
    with pytest.raises(InputError, match="train_world takes validated ones"):
        train_world(world, demos=[OPTIMAL10])
    with pytest.raises(DemoError, match="another map set-up"):
        train_world(World.from_grid(grid, corner_cutting=True), demos=[demo])
    assert train_world(world, learner="q", demos=[demo]).converged


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"learner": "q", "init": "random", "demo_shaping": 1.5}, "demo_shaping must be in"),
        ({"learner": "q", "init": "random", "demo_shaping": "yes"}, "demo_shaping must be a"),
        ({"learner": "q", "demo_shaping": 0.5}, "does not apply to init='heuristic'"),
        ({"learner": "dyna", "demo_shaping": 0.5}, "does not apply to learner 'dyna'"),
    ],
    ids=["range", "type", "heuristic", "dyna"],
)
def test_bad_demo_shaping_is_named(kwargs, word):
    with pytest.raises(InputError, match=word):
        train(paper_10x10(), demos=[OPTIMAL10], **kwargs)


def test_demo_shaping_without_demonstrations_is_refused():
    with pytest.raises(InputError, match="only with demonstrations"):
        train(paper_10x10(), learner="q", init="zero", demo_shaping=0.2)


def test_settings_record_the_demonstrations_and_the_shaping():
    grid = paper_10x10()
    assert train(grid, learner="q", init="zero").settings["demos"] == 0
    result = train(grid, learner="q", init="zero", demos=[OPTIMAL10, OPTIMAL10])
    assert (result.settings["demos"], result.settings["demo_shaping"]) == (2, 0.5)
    assert train(grid, learner="q", demos=[OPTIMAL10]).settings["demo_shaping"] == 0.0
    dyna = train(grid, learner="dyna", demos=[OPTIMAL10])
    assert dyna.settings["demo_shaping"] is None and dyna.stats["demo_model_seeded"] is True


# --- the CLI with good demonstrations ------------------------------------------------------
def test_solve_with_a_demo_file_reports_it_and_stays_optimal(capsys, tmp_path):
    path = write(tmp_path, "demo.txt", "\n".join(map(str, OPTIMAL10)) + "\n")
    code, out, err = run(capsys, "solve", PAPER10, "--learner", "q", "--init", "random",
                         "--demo", str(path))  # fmt: skip
    assert code == 0, err
    assert f"demonstration {path}: 10 moves, cost 11.2426" in out
    assert "optimal: yes" in out


def test_solve_json_lists_the_demonstrations(capsys, tmp_path):
    path = write(tmp_path, "demo.json", json.dumps(OPTIMAL10))
    argv = ["solve", PAPER10, "--json", "--learner", "q-replay", "--demo", str(path)]
    code, out, err = run(capsys, *argv, "--demo-path", " ".join(map(str, OPTIMAL10)))
    assert code == 0, err
    data = json.loads(out)
    assert data["optimal"] is True
    assert [d["source"] for d in data["demos"]] == [str(path), "--demo-path"]
    assert data["demos"][0]["nodes"] == OPTIMAL10
    assert data["settings"]["demos"] == 2


def test_solve_help_shows_the_demo_options_and_examples(capsys):
    code, out, _ = run(capsys, "solve", "--help")
    assert code == 0
    assert "--demo FILE" in out and "--demo-path CELLS" in out
    assert '--demo-path "30 20 11 12 13 24 35 36 37 38 39"' in out


def test_demo_follows_start_and_goal_options(capsys):
    code, _, err = run(capsys, "solve", PAPER8, "--start", "0,0", "--goal", "0,2",
                       "--demo-path", "0 1 2", "--learner", "q")  # fmt: skip
    assert code == 0, err
    code, _, err = run(capsys, "solve", PAPER8, "--demo-path", "0 1 2")
    assert code == 2 and "not at the start (6,2)" in err
