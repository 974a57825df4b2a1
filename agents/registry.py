"""Agents by name: ``abc``, ``de``, ``pso``, ``greedy`` and (with a trained model) ``rl``.

:func:`agent_factory` returns an :class:`AgentFactory`, a small frozen recipe that
builds a fresh agent when called. Recipes pickle, so the evaluator can ship them to
worker processes or Ray tasks; the agents' modules are imported only when one is built.
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from abc_env.policy import Policy

__all__ = [
    "AGENT_NAMES",
    "GOAL_METRICS",
    "AgentFactory",
    "agent_factory",
    "available_agents",
    "default_agents",
    "make_agent",
    "rl_available",
]

AGENT_NAMES: tuple[str, ...] = ("abc", "de", "pso", "greedy", "rl")
"""Every agent name the registry knows (``rl`` is offered only with a trained model)."""

GOAL_METRICS: tuple[str, ...] = ("euclidean", "geodesic")
"""Goal terms of the planners' objective (DESIGN.md §1)."""

_PLANNERS = {"abc": "ABCPlanner", "de": "DEPlanner", "pso": "PSOPlanner"}


def rl_available() -> tuple[bool, str]:
    """Whether ``rl`` can be built here, and why not if it cannot.

    It needs ``agents.rl`` to import, torch and stable-baselines3 to be installed, and
    the shipped model (``agents.rl.DEFAULT_MODEL``) with its JSON sidecar on disk.
    """
    for package in ("torch", "stable_baselines3"):
        if importlib.util.find_spec(package) is None:
            return False, f"{package} is not installed (pip install 'abc_env[rl]')"
    try:
        rl = importlib.import_module("abc_env.agents.rl")
    except ImportError as error:
        return False, f"abc_env.agents.rl does not import ({error})"
    model = getattr(rl, "DEFAULT_MODEL", None)
    if model is None or not model.is_file():
        return False, f"no trained model at {model} (train one with train-rl)"
    sidecar = rl.sidecar_path(model) if hasattr(rl, "sidecar_path") else model.with_suffix(".json")
    if not sidecar.is_file():
        return False, f"the model's sidecar {sidecar} is missing"
    return True, ""


_MODULES = dict.fromkeys(("abc", "de", "pso"), "abc_env.agents.planners")
_MODULES.update(greedy="abc_env.agents.greedy", rl="abc_env.agents.rl")


def available_agents() -> tuple[str, ...]:
    """The agent names that can be built in this installation."""
    return tuple(
        name
        for name in AGENT_NAMES
        if importlib.util.find_spec(_MODULES[name]) is not None
        and (name != "rl" or rl_available()[0])
    )


def default_agents() -> tuple[str, ...]:
    """What ``evaluate-agents`` compares by default: abc, de, pso, greedy (+ rl)."""
    return available_agents()


def _build_planner(factory: AgentFactory) -> Policy:
    planners = importlib.import_module("abc_env.agents.planners")
    kwargs: dict[str, Any] = {}
    if factory.budget is not None:
        kwargs["budget"] = factory.budget
    if factory.goal_metric is not None:
        kwargs["goal_metric"] = factory.goal_metric
    if factory.warm_start is not None:
        kwargs["warm_start"] = factory.warm_start
    return getattr(planners, _PLANNERS[factory.name])(**kwargs)


def _build_greedy(factory: AgentFactory) -> Policy:
    greedy = importlib.import_module("abc_env.agents.greedy")
    return greedy.GreedyPolicy()


def _build_rl(factory: AgentFactory) -> Policy:
    rl = importlib.import_module("abc_env.agents.rl")
    return rl.RLPolicy()


_BUILDERS: dict[str, Callable[[AgentFactory], Policy]] = {
    "abc": _build_planner,
    "de": _build_planner,
    "pso": _build_planner,
    "greedy": _build_greedy,
    "rl": _build_rl,
}


@dataclass(frozen=True)
class AgentFactory:
    """A picklable recipe for a fresh agent; call it to build one.

    Attributes:
        name: one of :data:`AGENT_NAMES`.
        budget: objective evaluations per step for the swarm planners (None: their
            default, 2,000); other agents ignore it.
        goal_metric: the planners' goal term, "euclidean" or "geodesic" (None: their
            default, "euclidean"); other agents ignore it.
        warm_start: seed the planners' populations with good guesses (True, their
            default) or start uniformly at random as the paper does (False); other
            agents ignore it.
    """

    name: str
    budget: int | None = None
    goal_metric: str | None = None
    warm_start: bool | None = None

    def __call__(self) -> Policy:
        """Build a new agent."""
        return _BUILDERS[self.name](self)

    @property
    def uses_budget(self) -> bool:
        """Whether ``budget`` and ``goal_metric`` change this agent (the planners)."""
        return self.name in _PLANNERS

    def describe(self) -> str:
        """The recipe as text, e.g. ``abc(budget=2000, goal_metric=euclidean)``."""
        if not self.uses_budget:
            return self.name
        budget = "default" if self.budget is None else self.budget
        metric = self.goal_metric or "euclidean"
        warm = "" if self.warm_start is None else f", warm_start={self.warm_start}"
        return f"{self.name}(budget={budget}, goal_metric={metric}{warm})"


def agent_factory(
    name: str,
    *,
    budget: int | None = None,
    goal_metric: str | None = None,
    warm_start: bool | None = None,
) -> AgentFactory:
    """Validate a name and options and return the recipe for that agent.

    Args:
        name: an agent name (case-insensitive), see :func:`available_agents`.
        budget: objective evaluations per step for the planners, >= 1.
        goal_metric: "euclidean" or "geodesic", for the planners.
        warm_start: warm-started (True) or uniform random (False) initial populations,
            for the planners; None keeps their default.

    Raises:
        ValueError: naming the valid agents for an unknown name, saying why ``rl`` is
            unavailable, or for a bad budget or goal metric.
    """
    key = str(name).strip().lower()
    if key not in AGENT_NAMES or (key != "rl" and key not in available_agents()):
        raise ValueError(f"unknown agent {name!r}; valid agents: {', '.join(available_agents())}")
    if key == "rl":
        ok, reason = rl_available()
        if not ok:
            raise ValueError(
                f"agent 'rl' is not available: {reason}; valid agents: "
                f"{', '.join(available_agents())}"
            )
    if budget is not None and (isinstance(budget, bool) or int(budget) != budget or budget < 1):
        raise ValueError(f"budget: expected an integer >= 1, got {budget!r}")
    if goal_metric is not None and goal_metric not in GOAL_METRICS:
        raise ValueError(
            f"goal_metric: expected one of {', '.join(GOAL_METRICS)}, got {goal_metric!r}"
        )
    if warm_start is not None and not isinstance(warm_start, bool):
        raise ValueError(f"warm_start: expected True or False, got {warm_start!r}")
    factory = AgentFactory(key, None if budget is None else int(budget), goal_metric, warm_start)
    if factory.uses_budget:
        try:  # planners are cheap to build: let them validate the options now
            factory()
        except ValueError as error:
            raise ValueError(f"agent {key!r}: {error}") from None
    return factory


def make_agent(name: str, **options: Any) -> Policy:
    """Build an agent by name (see :func:`agent_factory` for the options)."""
    return agent_factory(name, **options)()
