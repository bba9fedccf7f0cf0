"""The learner registry: the learners' names (as the CLI and the web API take them), their
one-line summaries and defaults, and the names of the initial Q-tables."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

__all__ = ["DEFAULT_LEARNER", "INITS", "LEARNERS", "InitName", "LearnerName", "LearnerSpec"]

LearnerName = Literal["q", "q-replay", "dyna"]
InitName = Literal["heuristic", "zero", "random"]
INITS: tuple[InitName, ...] = ("heuristic", "zero", "random")


@dataclass(frozen=True)
class LearnerSpec:
    """A registered learner: its name (used by the CLI), a one-line summary and its defaults."""

    name: str
    summary: str
    kind: str  # "q" or "dyna"
    replay: bool = False
    explorations: tuple[str, ...] = ("boltzmann", "epsilon", "greedy")
    defaults: dict[str, Any] = field(default_factory=dict)


_Q_DEFAULTS = {
    "exploration": "boltzmann",
    "alpha": 0.99,
    "gamma": 0.9,
    "init": "heuristic",
    "hit_penalty": 1.0,
    "max_episodes": 100_000,
    "max_env_steps": 100_000_000,
}

LEARNERS: dict[str, LearnerSpec] = {
    "q": LearnerSpec(
        "q",
        "the paper's one-step Q-learning (eq. 2) with Boltzmann exploration (eq. 4)",
        "q",
        defaults=dict(_Q_DEFAULTS),
    ),
    "q-replay": LearnerSpec(
        "q-replay",
        "Q-learning plus backward replay of each finished episode (Lin 1992)",
        "q",
        replay=True,
        defaults=dict(_Q_DEFAULTS),
    ),
    "dyna": LearnerSpec(
        "dyna",
        "Dyna on its learned (optimistic) model: explores in growing cost bounds, "
        "prioritized sweeps prove the optimal path",
        "dyna",
        explorations=("greedy",),
        defaults={"exploration": "greedy", "max_episodes": 10_000, "max_env_steps": 100_000_000},
    ),
}
DEFAULT_LEARNER: LearnerName = "dyna"
