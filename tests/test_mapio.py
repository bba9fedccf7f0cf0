"""Map files: ASCII, Moving AI .map/.scen and JSON; bad inputs; round trips; atomic writes."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from qpath import _atomic, maps
from qpath.errors import CellError, InputError, MapFormatError
from qpath.grid import Grid
from qpath.maps import (
    MAX_SIDE,
    Scenario,
    format_ascii,
    format_json,
    format_movingai,
    load_scenarios,
    parse_ascii,
    parse_json,
    parse_movingai,
    read_ascii,
    read_map,
    read_scen,
    resolve_scen_map,
    write_map,
)

from .conftest import movingai_file

#: Every map of the benchmark set with its (height, width), from SOURCES.md.
BENCHMARK_MAPS = {
    "arena": (49, 49),
    "den201d": (37, 37),
    "lak104d": (41, 41),
    "lak303d": (194, 194),
    "maze512-1-0": (512, 512),
    "random512-10-0": (512, 512),
    "8room_000": (512, 512),
    "AR0011SR": (512, 512),
    "Berlin_0_256": (256, 256),
}


def raises_format_error(function, *args, **kw) -> MapFormatError:
    with pytest.raises(MapFormatError) as info:
        function(*args, **kw)
    assert "\n" not in str(info.value)
    return info.value


def movingai_text(rows: list[str], header: str | None = None) -> str:
    header = header or f"type octile\nheight {len(rows)}\nwidth {len(rows[0])}\nmap\n"
    return header + "".join(row + "\n" for row in rows)


SCEN_HEADER = "version 1\n"
SCEN_LINE = "0\tsmall.map\t4\t3\t0\t0\t3\t2\t3.41421\n"
SMALL_MAP = movingai_text(["....", ".@@.", "...."])


# --- ASCII ------------------------------------------------------------------------------------
def test_ascii_map_reads_cells_start_and_goal():
    grid = parse_ascii("S.#\n.@.\n..G\n")
    assert grid.shape == (3, 3)
    assert grid.start == (0, 0) and grid.goal == (2, 2)
    assert grid.blocked.tolist() == [[0, 0, 1], [0, 1, 0], [0, 0, 0]]


@pytest.mark.parametrize(
    "text",
    ["S.\r\n.G\r\n", "S.\r.G", "; comment\n\nS.\n; more\n.G  \n\n", "S.\n.G"],
    ids=["crlf", "cr", "comments-blank-trailing-space", "no-final-newline"],
)
def test_ascii_map_accepts_line_ends_comments_and_blank_lines(text):
    assert parse_ascii(text) == Grid(np.zeros((2, 2), bool), start=(0, 0), goal=(1, 1))


def test_ascii_map_without_start_or_goal_has_none():
    grid = parse_ascii("..\n#.\n")
    assert grid.start is None and grid.goal is None


@pytest.mark.parametrize(
    ("text", "line", "column", "words"),
    [
        ("...\n..\n", 2, 3, ["ragged row", "2 cells", "expected 3"]),
        ("..\n...\n", 2, 3, ["ragged row", "3 cells", "expected 2"]),
        ("..x\n", 1, 3, ["unknown character 'x'"]),
        (".\t.\n", 1, 2, ["unknown character '\\t'"]),
        ("; note\n\n...\n.é.\n", 4, 2, ["unknown character 'é'"]),
        ("S.S\n", 1, 3, ["second start 'S'", "line 1, column 1"]),
        ("G..\n..G\n", 2, 3, ["second goal 'G'"]),
    ],
    ids=["short-row", "long-row", "unknown-char", "tab", "line-after-comment", "two-S", "two-G"],
)
def test_ascii_map_errors_name_file_line_and_column(text, line, column, words):
    error = raises_format_error(parse_ascii, text, path="m.txt")
    assert (error.path, error.line, error.column) == ("m.txt", line, column)
    assert str(error).startswith(f"m.txt:{line}:{column}: ")
    for word in words:
        assert word in str(error)


@pytest.mark.parametrize("text", ["", "\n\n", "; only a comment\n", "  \r\n"], ids=repr)
def test_ascii_map_without_rows_is_an_empty_map_error(text):
    error = raises_format_error(parse_ascii, text, path="e.txt")
    assert "empty map" in str(error) and error.path == "e.txt"


def test_ascii_map_over_the_side_limit_is_refused():
    error = raises_format_error(parse_ascii, "." * (MAX_SIDE + 1))
    assert "over the limit" in str(error)
    error = raises_format_error(parse_ascii, ".\n" * (MAX_SIDE + 1))
    assert f"more than {MAX_SIDE} rows" in str(error) and error.line == MAX_SIDE + 1


def test_grid_from_rows_goes_through_parse_ascii():
    assert Grid.from_rows(["S.", "#G"]) == parse_ascii("S.\n#G\n")


def test_format_ascii_draws_path_keeping_start_and_goal():
    grid = parse_ascii("S..\n.#.\n..G\n")
    path = [(0, 0), (0, 1), (0, 2), (1, 2), (2, 2)]
    assert format_ascii(grid, path) == "S**\n.#*\n..G\n"
    assert format_ascii(grid) == "S..\n.#.\n..G\n"


def test_format_ascii_refuses_path_cells_outside_the_map():
    with pytest.raises(CellError, match=r"\(3, 0\) is outside"):
        format_ascii(parse_ascii("..\n..\n"), [(0, 0), (3, 0)])


# --- Moving AI .map ----------------------------------------------------------------------------
def test_movingai_legend_swamp_is_free_water_is_blocked():
    grid = parse_movingai(movingai_text([".GS", "@OT", "W.."]))
    assert grid.blocked.tolist() == [[0, 0, 0], [1, 1, 1], [1, 0, 0]]
    assert grid.start is None and grid.goal is None


@pytest.mark.parametrize(
    "text",
    [
        "width 3\r\nTYPE octile\r\nHeight 2\r\nmap\r\n.@.\r\n...",
        "type octile\nheight 2\nwidth 3\nmap\n.@.\n...\n\n\n",
        "type Octile\n\nheight 2\nwidth 3\nMAP\n.@.\n...\n",
    ],
    ids=["any-order-crlf-no-final-newline", "trailing-blank-lines", "blank-header-line-case"],
)
def test_movingai_header_in_any_order_and_case(text):
    assert parse_movingai(text) == Grid(np.array([[0, 1, 0], [0, 0, 0]], bool))


HEADER = "type octile\nheight 2\nwidth 3\nmap\n"


@pytest.mark.parametrize(
    ("text", "line", "column", "words"),
    [
        ("type octile\nwidth 3\nmap\n...\n...\n", 3, None, ["missing header line 'height'"]),
        ("height 2\nwidth 3\nmap\n...\n...\n", 3, None, ["missing header line 'type'"]),
        ("type octile\nheight 2\nwidth 3\nwidth 3\nmap\n", 4, None, ["duplicate header 'width'"]),
        ("type octile\nheight two\nwidth 3\nmap\n", 2, 8, ["height 'two' is not an integer"]),
        ("type octile\nheight 2.5\nwidth 3\nmap\n", 2, 8, ["not an integer"]),
        ("type octile\nheight 0\nwidth 3\nmap\n", 2, 8, ["height 0 is outside 1..4096"]),
        ("type hex\nheight 2\nwidth 3\nmap\n", 1, 6, ["unknown map type 'hex'"]),
        ("type octile\ndepth 2\nmap\n", 2, 1, ["bad header line 'depth 2'"]),
        ("type octile\nheight 2 3\nmap\n", 2, 1, ["bad header line"]),
        ("...\n...\n", 1, 1, ["bad header line '...'"]),
        ("type octile\nheight 2\nwidth 3\n", 3, None, ["without a 'map' line"]),
        (HEADER + "...\n", 6, None, ["1 map rows, expected height 2"]),
        (HEADER + "...\n...\n...\n", 7, None, ["3 map rows, expected height 2"]),
        (HEADER + "...\n..\n", 6, 3, ["ragged row: 2 cells, expected 3", "declared width"]),
        (HEADER + "...\n.x.\n", 6, 2, ["unknown character 'x'"]),
        (HEADER + "...\n.#.\n", 6, 2, ["unknown character '#'"]),
    ],
    ids=[
        "missing-height",
        "missing-type",
        "duplicate-width",
        "word-height",
        "float-height",
        "zero-height",
        "unknown-type",
        "unknown-key",
        "two-values",
        "no-header",
        "no-map-line",
        "too-few-rows",
        "too-many-rows",
        "ragged-row",
        "unknown-char",
        "ascii-hash",
    ],
)
def test_movingai_errors_name_file_line_and_column(text, line, column, words):
    error = raises_format_error(parse_movingai, text, path="m.map")
    assert (error.path, error.line, error.column) == ("m.map", line, column)
    for word in words:
        assert word in str(error)


@pytest.mark.parametrize("key", ["height", "width"])
def test_movingai_oversized_header_is_refused_before_the_rows(key):
    sides = {"height": 2, "width": 2, key: MAX_SIDE + 1}
    text = f"type octile\nheight {sides['height']}\nwidth {sides['width']}\nmap\n"
    error = raises_format_error(parse_movingai, text, path="big.map")
    assert f"{key} {MAX_SIDE + 1} is outside 1..{MAX_SIDE}" in str(error)
    assert error.line == (2 if key == "height" else 3)


def test_format_movingai_writes_header_and_rows():
    grid = parse_ascii("S.#\n..G\n")
    assert format_movingai(grid) == "type octile\nheight 2\nwidth 3\nmap\n..@\n...\n"


# --- JSON ---------------------------------------------------------------------------------------
def json_map(**changes) -> str:
    data = {
        "format": "qpath-map",
        "version": 1,
        "height": 2,
        "width": 3,
        "rows": ["..#", "@.."],
        "start": [0, 0],
        "goal": [1, 2],
    }
    data.update(changes)
    return json.dumps({k: v for k, v in data.items() if v is not ...})


def test_json_map_reads_rows_start_and_goal():
    grid = parse_json(json_map())
    assert grid == Grid(np.array([[0, 0, 1], [1, 0, 0]], bool), start=(0, 0), goal=(1, 2))
    assert parse_json(json_map(start=None, goal=None)).start is None


@pytest.mark.parametrize(
    ("changes", "words"),
    [
        ({"format": "other"}, ["format: expected 'qpath-map'"]),
        ({"format": ...}, ["missing field 'format'"]),
        ({"version": 2}, ["version: expected 1, got 2"]),
        ({"version": True}, ["version: expected 1, got True"]),
        ({"height": "2"}, ["height: expected an integer"]),
        ({"width": 0}, ["width: expected an integer in 1..4096, got 0"]),
        ({"height": MAX_SIDE + 1}, ["height: expected an integer"]),
        ({"rows": "..#"}, ["rows: expected a list of 2 strings, got str"]),
        ({"rows": ["..#"]}, ["rows: expected a list of 2 strings, got 1 rows"]),
        ({"rows": ["..#", 7]}, ["rows[1]: expected a string, got int"]),
        ({"rows": ["..#", "@."]}, ["rows[1]: ragged row: 2 cells, expected 3"]),
        ({"rows": ["..#", "@.x"]}, ["rows[1]: unknown character 'x'", "column 3"]),
        ({"rows": ["S.#", "@.."]}, ["rows[0]: unknown character 'S'"]),
        ({"start": [0]}, ["start: expected [row, col] or null"]),
        ({"goal": [1, True]}, ["goal: expected [row, col] or null"]),
        ({"start": [5, 0]}, ["start (5, 0) is outside the 2x3 map"]),
        ({"goal": [0, 2]}, ["goal (0, 2) is on a blocked cell"]),
    ],
    ids=[
        "wrong-format",
        "no-format",
        "version-2",
        "version-bool",
        "height-string",
        "width-zero",
        "height-over-limit",
        "rows-string",
        "rows-count",
        "row-not-string",
        "row-ragged",
        "row-unknown-char",
        "row-start-letter",
        "start-short",
        "goal-bool",
        "start-outside",
        "goal-blocked",
    ],
)
def test_json_map_errors_name_the_field(changes, words):
    error = raises_format_error(parse_json, json_map(**changes), path="m.json")
    assert str(error).startswith("m.json: ")
    for word in words:
        assert word in str(error)


@pytest.mark.parametrize(
    ("text", "line", "column"),
    [('{"format": "qpath-map",\n  "version": }', 2, 14), ("[" * 100_000, None, None), ("", 1, 1)],
    ids=["syntax", "too-deep", "empty"],
)
def test_invalid_json_names_line_and_column(text, line, column):
    error = raises_format_error(parse_json, text, path="m.json")
    assert "invalid JSON" in str(error)
    assert (error.line, error.column) == (line, column)


def test_json_that_is_not_an_object_is_refused():
    error = raises_format_error(parse_json, "[1, 2]")
    assert "expected a JSON object, got list" in str(error)


def test_format_json_is_valid_json_with_all_fields():
    data = json.loads(format_json(parse_ascii("S.#\n..G\n")))
    assert data == {
        "format": "qpath-map",
        "version": 1,
        "height": 2,
        "width": 3,
        "rows": ["..#", "..."],
        "start": [0, 0],
        "goal": [1, 2],
    }


# --- round trips ------------------------------------------------------------------------------
@st.composite
def grids(draw, *, markers: bool = True, distinct: bool = True) -> Grid:
    """Random blocked arrays up to 12x12, with or without start and goal on free cells."""
    shape = draw(st.tuples(st.integers(1, 12), st.integers(1, 12)))
    blocked = draw(arrays(bool, shape))
    free = [tuple(int(v) for v in cell) for cell in np.argwhere(~blocked)]
    start = goal = None
    if markers and free:
        start = draw(st.none() | st.sampled_from(free))
        others = [cell for cell in free if not (distinct and cell == start)]
        goal = draw(st.none() | st.sampled_from(others)) if others else None
    return Grid(blocked, start=start, goal=goal)


@pytest.fixture(scope="module")
def round_trip_folder(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("round-trip")


@settings(max_examples=60, deadline=None)
@given(grid=grids())
def test_ascii_file_round_trip_gives_an_equal_grid(grid, round_trip_folder):
    path = round_trip_folder / "map.txt"
    write_map(grid, path)
    assert read_map(path) == grid


@settings(max_examples=60, deadline=None)
@given(grid=grids(distinct=False))
def test_json_file_round_trip_gives_an_equal_grid(grid, round_trip_folder):
    path = round_trip_folder / "map.json"
    write_map(grid, path)
    assert read_map(path) == grid


@settings(max_examples=60, deadline=None)
@given(grid=grids())
def test_movingai_file_round_trip_keeps_cells_but_not_start_and_goal(grid, round_trip_folder):
    path = round_trip_folder / "map.map"
    write_map(grid, path)
    assert read_map(path) == grid.replace(start=None, goal=None)


def test_ascii_file_cannot_hold_start_equal_to_goal(tmp_path):
    grid = Grid(np.zeros((2, 2), bool), start=(1, 1), goal=(1, 1))
    with pytest.raises(InputError, match=r"use \.json"):
        write_map(grid, tmp_path / "same.txt")
    assert not (tmp_path / "same.txt").exists()


# --- reading and writing files -----------------------------------------------------------------
@pytest.mark.parametrize(
    ("name", "content"),
    [
        ("grid.map", SMALL_MAP),
        ("grid.MAP", SMALL_MAP),
        ("grid.txt", SMALL_MAP),
        ("grid", SMALL_MAP.replace("\n", "\r\n")),
        ("grid.json", format_json(parse_movingai(SMALL_MAP))),
        ("grid.txt", "....\n.##.\n....\n"),
        ("grid.txt", "\ufeff....\n.##.\n....\n"),
    ],
    ids=["map", "upper-suffix", "txt-with-header", "no-suffix-crlf", "json", "ascii", "bom"],
)
def test_read_map_dispatches_on_suffix_and_content(tmp_path, name, content):
    path = tmp_path / name
    path.write_bytes(content.encode())
    assert read_map(path) == parse_movingai(SMALL_MAP)


def test_read_map_errors_of_the_parsers_name_the_file(tmp_path):
    path = tmp_path / "bad.txt"
    path.write_text("..\n.x\n")
    error = raises_format_error(read_map, path)
    assert str(error) == f"{path}:2:2: unknown character 'x' (expected one of . # @ S G)"


def _make_bad_file(tmp_path: Path, kind: str) -> Path:
    path = tmp_path / f"{kind}.txt"
    if kind == "missing":
        return path
    if kind == "in-missing-folder":
        return tmp_path / "nope" / "m.txt"
    if kind == "directory":
        path.mkdir()
    elif kind == "nul-bytes":
        path.write_bytes(b"..\x00.\n")
    elif kind == "not-utf8":
        path.write_bytes(b"..\xff\xfe\n")
    elif kind == "empty":
        path.write_bytes(b"")
    elif kind == "too-large":
        path.write_bytes(b".." * 600 + b"\n")
    return path


@pytest.mark.parametrize(
    ("kind", "reason"),
    [
        ("missing", "no such file"),
        ("in-missing-folder", "no such file"),
        ("directory", "is a directory"),
        ("nul-bytes", "binary file, not a map"),
        ("not-utf8", "binary file, not a map"),
        ("empty", "empty file"),
        ("too-large", "file too large"),
    ],
    ids=[
        "missing",
        "in-missing-folder",
        "directory",
        "nul-bytes",
        "not-utf8",
        "empty",
        "too-large",
    ],
)
def test_read_map_bad_files_give_one_line_errors_naming_the_file(
    tmp_path, monkeypatch, kind, reason
):
    monkeypatch.setattr(maps._text, "MAX_FILE_BYTES", 1000)
    path = _make_bad_file(tmp_path, kind)
    for reader in (read_map, read_ascii):
        error = raises_format_error(reader, path)
        assert str(error).startswith(f"{path}: {reason}")
        assert error.path == str(path)


def test_read_map_refuses_a_scenario_file(tmp_path):
    path = tmp_path / "a.map.scen"
    path.write_text(SCEN_HEADER + SCEN_LINE)
    assert "not a map" in str(raises_format_error(read_map, path))


def test_read_map_on_a_fifo_is_refused_without_blocking(tmp_path):
    if not hasattr(os, "mkfifo"):
        pytest.skip("no FIFOs on this platform")
    path = tmp_path / "pipe.txt"
    os.mkfifo(path)
    assert "not a regular file" in str(raises_format_error(read_map, path))


def test_write_map_into_a_missing_folder_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="cannot write map"):
        write_map(parse_ascii("S.\n.G\n"), tmp_path / "missing" / "m.txt")


# --- atomic writes ----------------------------------------------------------------------------
def test_atomic_write_replaces_the_file_and_leaves_no_temporary(tmp_path):
    path = tmp_path / "out.txt"
    path.write_text("old")
    path.chmod(0o640)
    _atomic.atomic_write_text(path, "new\n")
    assert path.read_bytes() == b"new\n"
    assert (path.stat().st_mode & 0o777) == 0o640
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]


def test_atomic_write_failure_keeps_the_old_file(tmp_path, monkeypatch):
    path = tmp_path / "out.bin"
    path.write_bytes(b"old")

    def broken_fsync(fd):
        raise OSError(5, "Input/output error")

    monkeypatch.setattr(_atomic.os, "fsync", broken_fsync)
    with pytest.raises(OSError, match="Input/output"):
        _atomic.atomic_write_bytes(path, b"new")
    assert path.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.bin"]


def test_atomic_write_through_a_symlink_replaces_the_target(tmp_path):
    target = tmp_path / "real.txt"
    target.write_text("old")
    link = tmp_path / "link.txt"
    link.symlink_to(target)
    _atomic.atomic_write_text(link, "new")
    assert link.is_symlink() and target.read_text() == "new"


# --- scenarios --------------------------------------------------------------------------------
def write_scen(folder: Path, lines: str, *, map_text: str = SMALL_MAP) -> Path:
    (folder / "small.map").write_text(map_text)
    scen = folder / "small.map.scen"
    scen.write_text(lines)
    return scen


def test_read_scen_swaps_x_and_y_into_row_and_col(tmp_path):
    scen = write_scen(tmp_path, SCEN_HEADER + SCEN_LINE + "1 small.map 4 3 3 0 0 2 4.5\n")
    first, second = read_scen(scen)
    assert first == Scenario(0, 0, "small.map", 4, 3, (0, 0), (2, 3), 3.41421)
    assert second == Scenario(1, 1, "small.map", 4, 3, (0, 3), (2, 0), 4.5)


@pytest.mark.parametrize(
    ("text", "line", "column", "words"),
    [
        ("version 2\n" + SCEN_LINE, 1, None, ["unsupported scenario version '2'"]),
        (SCEN_LINE, 1, None, ["expected the header 'version 1'"]),
        ("\n\n", None, None, ["no 'version 1' header"]),
        (SCEN_HEADER + "0 small.map 4 3 0 0 3 2\n", 2, None, ["expected 9 fields", "got 8"]),
        (SCEN_HEADER + "0 small.map 4 3 0 0 3 2 1 9\n", 2, None, ["got 10"]),
        (SCEN_HEADER + "x small.map 4 3 0 0 3 2 1\n", 2, 1, ["bucket 'x' is not"]),
        (SCEN_HEADER + "0 small.map 4 3 0.5 0 3 2 1\n", 2, 17, ["start_x '0.5'"]),
        (SCEN_HEADER + "0 small.map 4 3 0 -1 3 2 1\n", 2, 19, ["start_y '-1' is not a non-neg"]),
        (SCEN_HEADER + "0 small.map 4 3 0 0 3 2 nan\n", 2, 25, ["optimal 'nan'"]),
        (SCEN_HEADER + "0 small.map 4 3 0 0 3 2 long\n", 2, 25, ["optimal 'long'"]),
        (SCEN_HEADER + "0 small.map 0 3 0 0 3 2 1\n", 2, 13, ["width 0 is outside 1..4096"]),
        (SCEN_HEADER + "0 small.map 4 3 4 0 3 2 1\n", 2, 17, ["start_x 4 is outside 0..3"]),
        (SCEN_HEADER + "0 small.map 4 3 0 0 3 3 1\n", 2, 23, ["goal_y 3 is outside 0..2"]),
    ],
    ids=[
        "version-2",
        "no-header",
        "blank",
        "8-fields",
        "10-fields",
        "bucket-word",
        "float-coordinate",
        "negative-coordinate",
        "nan-optimal",
        "word-optimal",
        "zero-width",
        "start-outside-width",
        "goal-outside-height",
    ],
)
def test_scenario_errors_name_line_and_field(tmp_path, text, line, column, words):
    scen = write_scen(tmp_path, text)
    error = raises_format_error(read_scen, scen)
    assert (error.path, error.line, error.column) == (str(scen), line, column)
    for word in words:
        assert word in str(error)


def test_load_scenarios_reads_the_map_next_to_the_scen_file(tmp_path):
    grid, scenarios = load_scenarios(write_scen(tmp_path, SCEN_HEADER + SCEN_LINE))
    assert grid == parse_movingai(SMALL_MAP)
    assert [s.goal for s in scenarios] == [(2, 3)]


@pytest.mark.parametrize(
    ("line", "words"),
    [
        ("0\tsmall.map\t5\t3\t0\t0\t3\t2\t1\n", ["5x3 map (width x height)", "small.map is 4x3"]),
        ("0\tsmall.map\t4\t3\t1\t1\t3\t2\t1\n", ["start (1, 1) is a blocked cell of small.map"]),
        ("0\tother.map\t4\t3\t0\t0\t3\t2\t1\n", ["'other.map' differs from 'small.map'"]),
    ],
    ids=["size-mismatch", "start-blocked", "second-map"],
)
def test_load_scenarios_checks_each_line_against_the_map(tmp_path, line, words):
    scen = write_scen(tmp_path, SCEN_HEADER + SCEN_LINE + line)
    error = raises_format_error(load_scenarios, scen)
    assert (error.path, error.line) == (str(scen), 3)
    for word in words:
        assert word in str(error)


def test_load_scenarios_of_a_file_without_scenarios_is_an_error(tmp_path):
    assert "no scenarios" in str(
        raises_format_error(load_scenarios, write_scen(tmp_path, "version 1\n"))
    )


def test_resolve_scen_map_prefers_the_relative_path_then_the_bare_name(tmp_path):
    scen = write_scen(tmp_path, SCEN_HEADER)
    assert resolve_scen_map(scen, "maps/dao/small.map") == tmp_path / "small.map"
    assert resolve_scen_map(scen, "maps\\dao\\small.map") == tmp_path / "small.map"
    nested = tmp_path / "maps" / "dao" / "small.map"
    nested.parent.mkdir(parents=True)
    nested.write_text(SMALL_MAP)
    assert resolve_scen_map(scen, "maps/dao/small.map") == nested


def test_resolve_scen_map_names_the_places_it_looked(tmp_path):
    scen = write_scen(tmp_path, SCEN_HEADER)
    error = raises_format_error(resolve_scen_map, scen, "maps/x/gone.map")
    assert "'maps/x/gone.map' not found" in str(error) and "gone.map" in str(error)
    assert error.path == str(scen)


# --- the Moving AI benchmark set --------------------------------------------------------------
@pytest.mark.parametrize(("name", "shape"), BENCHMARK_MAPS.items(), ids=list(BENCHMARK_MAPS))
def test_every_benchmark_map_reads_with_its_declared_size(name, shape):
    grid = read_map(movingai_file(f"{name}.map"))
    assert grid.shape == shape
    assert grid.start is None and grid.goal is None
    assert 0 < int(grid.blocked.sum()) < grid.cells


@pytest.mark.parametrize(
    ("name", "count", "first", "last"),
    [
        (
            "arena",
            160,
            Scenario(0, 0, "maps/dao/arena.map", 49, 49, (11, 1), (12, 1), 1.0),
            Scenario(159, 15, "maps/dao/arena.map", 49, 49, (7, 1), (46, 47), 62.1543),
        ),
        (
            "AR0011SR",
            1280,
            Scenario(0, 61, "maps/bgmaps/AR0011SR.map", 512, 512, (395, 210), (201, 87), 244.95),
            Scenario(1279, 0, "maps/bgmaps/AR0011SR.map", 512, 512, (125, 443), (123, 441), 2.83),
        ),
        (
            "Berlin_0_256",
            930,
            Scenario(0, 0, "Berlin_0_256.map", 256, 256, (165, 248), (164, 249), 2.0),
            Scenario(929, 92, "Berlin_0_256.map", 256, 256, (25, 9), (251, 245), 369.4457428),
        ),
    ],
    ids=["dao-tabs", "bg512-version-1.0-spaces", "city-bare-name-8-decimals"],
)
def test_benchmark_scenarios_read_in_each_format(name, count, first, last):
    scenarios = read_scen(movingai_file(f"{name}.map.scen"))
    assert len(scenarios) == count
    assert scenarios[0] == first and scenarios[-1] == last


@pytest.mark.parametrize("name", list(BENCHMARK_MAPS))
def test_benchmark_scenarios_start_and_goal_are_free_cells_of_their_map(name):
    grid, scenarios = load_scenarios(movingai_file(f"{name}.map.scen"))
    assert grid.shape == BENCHMARK_MAPS[name]
    starts = np.array([s.start for s in scenarios])
    goals = np.array([s.goal for s in scenarios])
    assert not grid.blocked[starts[:, 0], starts[:, 1]].any()
    assert not grid.blocked[goals[:, 0], goals[:, 1]].any()
    assert [s.index for s in scenarios] == list(range(len(scenarios)))


def test_maps_package_reexports_the_names_of_its_modules():
    from qpath.maps import _read_text, _text, ascii, files, generators, jsonmap, movingai, scen

    assert _read_text is _text._read_text  # qpath.learn.demo reads demonstrations with it
    modules = (ascii, files, generators, jsonmap, movingai, scen)
    for module in modules:
        for name in module.__all__:
            assert getattr(maps, name) is getattr(module, name), (module.__name__, name)
    assert set(maps.__all__) == {n for m in modules for n in m.__all__} | {
        "MAX_FILE_BYTES",
        "MAX_SIDE",
    }


def test_grid_from_rows_reads_rows_as_the_ascii_reader_does():
    rows = ["; a comment", "S.#", "", "..G"]
    assert Grid.from_rows(rows) == parse_ascii("\n".join(rows))
    with pytest.raises(MapFormatError, match=r"^2:3: unknown character 'x'"):
        Grid.from_rows(["...", "..x"])
