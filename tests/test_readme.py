"""The README's examples stay true: every ``console`` block is run and its output compared.

A ``console`` block holds ``$ qpath ...`` lines, each followed by the lines it prints. Each command
is run in-process (``qpath.cli.main(argv)``) from the repository root, and what it prints on
stdout must match the block: durations (``12.8 ms``, ``628 µs``, ``1.2 s``) match any duration,
and a line ``...`` matches any number of lines. A ``python`` block is run too, and the comment
after each ``print(...)`` is the line that call must print.
"""

from __future__ import annotations

import ast
import io
import re
import shlex
import tokenize
from dataclasses import dataclass
from pathlib import Path

import pytest

import qpath
from qpath.cli import main

from .conftest import ROOT

README = ROOT / "README.md"

_FENCE = re.compile(r"^```(\w*)[ \t]*\n(.*?)^```[ \t]*$", re.MULTILINE | re.DOTALL)
_DURATION = re.compile(r"\d+(?:[.,]\d+)*\s?(?:ns|µs|us|ms|s|min|h)\b")
_ANY_LINES = "..."


@dataclass(frozen=True)
class Block:
    language: str
    line: int  # line of the opening fence in README.md, 1-based
    text: str


def readme_blocks(path: Path = README) -> list[Block]:
    """The fenced code blocks of ``path``, in order."""
    source = path.read_text(encoding="utf-8")
    return [
        Block(m.group(1), source.count("\n", 0, m.start()) + 1, m.group(2))
        for m in _FENCE.finditer(source)
    ]


def console_sessions(text: str) -> list[tuple[str, list[str]]]:
    """The ``$ command`` lines of a console block, each with the lines shown after it."""
    sessions: list[tuple[str, list[str]]] = []
    for line in text.splitlines():
        if line.startswith("$ "):
            sessions.append((line[2:].strip(), []))
        elif sessions:
            sessions[-1][1].append(line.rstrip())
        elif line.strip():
            raise AssertionError(f"output before any '$ ' command: {line!r}")
    return sessions


def line_pattern(expected: str) -> re.Pattern[str]:
    """A regex for one expected line: literal text, with every duration a wildcard duration."""
    literal = [re.escape(piece) for piece in _DURATION.split(expected)]
    return re.compile(_DURATION.pattern.join(literal))


def lines_match(expected: list[str], actual: list[str]) -> bool:
    """Whether ``actual`` matches ``expected``, where a line ``...`` stands for any lines."""
    if not expected:
        return not actual
    head, rest = expected[0], expected[1:]
    if head.strip() == _ANY_LINES:
        return any(lines_match(rest, actual[skip:]) for skip in range(len(actual) + 1))
    return (
        bool(actual)
        and line_pattern(head).fullmatch(actual[0]) is not None
        and lines_match(rest, actual[1:])
    )


def _block_id(block: Block) -> str:
    return f"{block.language}-README.md:{block.line}"


CONSOLE = [b for b in readme_blocks() if b.language == "console"]
PYTHON = [b for b in readme_blocks() if b.language == "python"]


def test_readme_has_console_and_python_examples():
    assert CONSOLE and PYTHON
    assert all(console_sessions(block.text) for block in CONSOLE)


@pytest.mark.parametrize("block", CONSOLE, ids=_block_id)
def test_readme_console_example_prints_what_it_shows(block, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    for command, expected in console_sessions(block.text):
        argv = shlex.split(command)
        assert argv[0] == "qpath", f"README.md:{block.line}: only qpath commands are run"
        capsys.readouterr()
        code = main(argv[1:])
        out, err = capsys.readouterr()
        assert code == 0, f"$ {command}\nexit code {code}\n{err}"
        actual = [line.rstrip() for line in out.splitlines()]
        assert lines_match(expected, actual), (
            f"README.md:{block.line}: $ {command}\n--- shown\n"
            + "\n".join(expected)
            + "\n--- printed\n"
            + "\n".join(actual)
        )


def _qpath_names(source: str) -> set[str]:
    """The ``qpath.NAME`` attributes that ``source`` uses."""
    return {
        node.attr
        for node in ast.walk(ast.parse(source))
        if isinstance(node, ast.Attribute)
        and isinstance(node.value, ast.Name)
        and node.value.id == "qpath"
    }


def _printed_comments(source: str) -> list[str]:
    """The comment after each ``print(...)`` line: the line that call is shown to print."""
    lines = source.splitlines()
    comments = []
    for token in tokenize.generate_tokens(io.StringIO(source).readline):
        if token.type == tokenize.COMMENT:
            row, col = token.start
            if "print(" in lines[row - 1][:col]:
                comments.append(token.string[1:].strip())
    return comments


@pytest.mark.parametrize("block", PYTHON, ids=_block_id)
def test_readme_python_example_prints_what_it_shows(block, capsys, monkeypatch):
    missing = sorted(name for name in _qpath_names(block.text) if not hasattr(qpath, name))
    assert not missing, f"README.md:{block.line} uses qpath.{', qpath.'.join(missing)}: not public"
    monkeypatch.chdir(ROOT)
    exec(compile(block.text, f"README.md:{block.line}", "exec"), {"__name__": "__readme__"})
    actual = [line.rstrip() for line in capsys.readouterr().out.splitlines()]
    expected = _printed_comments(block.text)
    assert lines_match(expected, actual), (
        f"README.md:{block.line}\n--- shown\n"
        + "\n".join(expected)
        + "\n--- printed\n"
        + "\n".join(actual)
    )


@pytest.mark.parametrize(
    ("expected", "actual", "match"),
    [
        (["took 12.8 ms"], ["took 628 µs"], True),
        (["took 12.8 ms"], ["took 1.2 s"], True),
        (["3,498 env steps"], ["3,499 env steps"], False),
        (["a", "..."], ["a", "b", "c"], True),
        (["a", "...", "d"], ["a", "b", "c", "d"], True),
        (["a", "...", "d"], ["a", "b", "c"], False),
        (["a"], ["a", "b"], False),
        (["a", "b"], ["a"], False),
    ],
    ids=["ms-us", "ms-s", "counts-exact", "tail", "middle", "middle-missing", "extra", "short"],
)
def test_output_matching_treats_durations_and_dots_as_wildcards(expected, actual, match):
    assert lines_match(expected, actual) is match
