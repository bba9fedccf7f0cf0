"""The summary of a bench run: one entry per map and solver (:func:`summarize`)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["summarize"]


def _median(values: list[float]) -> float | None:
    return float(np.median(values)) if values else None


def _p95(values: list[float]) -> float | None:
    return float(np.percentile(values, 95)) if values else None


def _ratio(a: float | None, b: float | None) -> float | None:
    return a / b if a is not None and b else None


def summarize(rows: Sequence[dict]) -> list[dict]:
    """One entry per map and solver (in order of appearance), then ``map='ALL'`` per solver.

    Fields: ``map``, ``solver``, ``scenarios``, ``optimal`` (count), ``optimal_rate``,
    ``reasons`` (count per reason of the rows that are not optimal), ``episodes_median`` /
    ``episodes_p95``, ``env_steps_median``, ``env_steps_per_path_step`` (median over rows of
    env steps / moves of the optimal path), and the timings ``seconds_median`` / ``seconds_p95``,
    ``referee_seconds`` / ``referee_warm_seconds`` (median of the rows' referee queries),
    ``time_ratio`` / ``time_ratio_warm`` (``seconds_median`` over those; ``None`` for ``ALL``,
    which mixes maps). Percentiles interpolate linearly (``numpy.percentile``).
    """
    groups: dict[tuple[str, str], list[dict]] = {}
    for row in rows:
        groups.setdefault((row["map"], row["solver"]), []).append(row)
    maps = list(dict.fromkeys(m for m, _ in groups))
    if len(maps) > 1:
        for row in rows:
            groups.setdefault(("ALL", row["solver"]), []).append(row)
    return [_summary_entry(m, s, g, per_map=m != "ALL") for (m, s), g in groups.items()]


def _summary_entry(map_name: str, solver: str, rows: list[dict], *, per_map: bool) -> dict:
    optimal = sum(bool(r["optimal"]) for r in rows)
    reasons: dict[str, int] = {}
    for r in rows:
        if not r["optimal"]:
            reasons[r["reason"]] = reasons.get(r["reason"], 0) + 1
    per_step = [r["env_steps"] / r["referee_moves"] for r in rows if r["referee_moves"]]
    seconds = _median([r["seconds"] for r in rows])
    referee = _median([r["referee_seconds"] for r in rows]) if per_map else None
    referee_warm = _median([r["referee_warm_seconds"] for r in rows]) if per_map else None
    return {
        "map": map_name,
        "solver": solver,
        "scenarios": len(rows),
        "optimal": optimal,
        "optimal_rate": optimal / len(rows),
        "reasons": dict(sorted(reasons.items())),
        "episodes_median": _median([r["episodes"] for r in rows]),
        "episodes_p95": _p95([r["episodes"] for r in rows]),
        "env_steps_median": _median([r["env_steps"] for r in rows]),
        "env_steps_per_path_step": _median(per_step),
        "seconds_median": seconds,
        "seconds_p95": _p95([r["seconds"] for r in rows]),
        "referee_seconds": referee,
        "referee_warm_seconds": referee_warm,
        "time_ratio": _ratio(seconds, referee),
        "time_ratio_warm": _ratio(seconds, referee_warm),
    }
