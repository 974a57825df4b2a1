"""Old module paths of release 0.2, kept importable for one release (CHANGELOG.md lists them).

Release 0.3 moved modules into packages by job (``abc_env.scenario`` is now
``abc_env.scenarios.scenario``, ``abc_env.agents.search`` is ``abc_env.agents.optimizers.base``,
...). Importing an old path imports the new module under both names and warns once with a
``DeprecationWarning``; pickles that name old paths still load. Installed on ``import abc_env``.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import warnings
from types import ModuleType

__all__ = ["MOVED", "install"]

MOVED: dict[str, str] = {
    "abc_env.env": "abc_env.envs.parallel",
    "abc_env.centralized": "abc_env.envs.centralized",
    "abc_env.wrappers": "abc_env.envs.wrappers",
    "abc_env.actions": "abc_env.envs.actions",
    "abc_env.infos": "abc_env.envs.infos",
    "abc_env.rewards": "abc_env.envs.rewards",
    "abc_env.observations": "abc_env.envs.observations",
    "abc_env.kernels": "abc_env.envs.observation_kernels",
    "abc_env.physics": "abc_env.world.physics",
    "abc_env.geometry": "abc_env.world.geometry",
    "abc_env.world_view": "abc_env.world.view",
    "abc_env.scenario": "abc_env.scenarios.scenario",
    "abc_env.scenario_files": "abc_env.scenarios.files",
    "abc_env.random_scenarios": "abc_env.scenarios.random_maps",
    "abc_env.crossing_scenarios": "abc_env.scenarios.crossing",
    "abc_env.shortest_path": "abc_env.scenarios.shortest_path",
    "abc_env.agents.checks": "abc_env.agents.validation",
    "abc_env.agents.objective_config": "abc_env.agents.objective.config",
    "abc_env.agents.objective_geometry": "abc_env.agents.objective.geometry",
    "abc_env.agents.objective_kernels": "abc_env.agents.objective.setup_kernels",
    "abc_env.agents.evaluate_kernels": "abc_env.agents.objective.evaluate_kernels",
    "abc_env.agents.search": "abc_env.agents.optimizers.base",
    "abc_env.agents.abc": "abc_env.agents.optimizers.abc",
    "abc_env.agents.abc_colony": "abc_env.agents.optimizers.abc_colony",
    "abc_env.agents.de": "abc_env.agents.optimizers.de",
    "abc_env.agents.pso": "abc_env.agents.optimizers.pso",
    "abc_env.agents.optimizer_kernels": "abc_env.agents.optimizers.engine.kernels",
    "abc_env.agents.optimizer_loop": "abc_env.agents.optimizers.engine.loop",
    "abc_env.agents.fused_loop": "abc_env.agents.optimizers.engine.fused_loop",
    "abc_env.agents.geodesic": "abc_env.agents.fields.geodesic",
    "abc_env.agents.field_kernel": "abc_env.agents.fields.dijkstra",
    "abc_env.agents.planners": "abc_env.agents.planning.planners",
    "abc_env.agents.decomposition": "abc_env.agents.planning.decomposition",
    "abc_env.agents.deadlock": "abc_env.agents.planning.deadlock",
    "abc_env.agents.prioritized": "abc_env.agents.planning.warm_start",
    "abc_env.agents.greedy": "abc_env.agents.baselines.greedy",
    "abc_env.agents.orca": "abc_env.agents.baselines.orca",
    "abc_env.agents.rvo_simulator": "abc_env.agents.baselines.rvo_simulator",
    "abc_env.agents.rl_actor": "abc_env.agents.rl.actor",
    "abc_env.agents.evaluate_cli": "abc_env.agents.cli.evaluate",
    "abc_env.agents.registry": "abc_env.agents.cli.registry",
    "abc_env.agents.paper": "abc_env.agents.experiments.paper",
    "abc_env.agents.paper.report": "abc_env.agents.experiments.paper.reporting.report",
    "abc_env.agents.paper.comparisons": "abc_env.agents.experiments.paper.reporting.comparisons",
    "abc_env.agents.paper.figures": "abc_env.agents.experiments.paper.reporting.figures",
    "abc_env.agents.paper.markdown": "abc_env.agents.experiments.paper.reporting.markdown",
    "abc_env.agents.paper.measures": "abc_env.agents.experiments.paper.reporting.measures",
    "abc_env.agents.paper.stats": "abc_env.agents.experiments.paper.reporting.stats",
    "abc_env.agents.paper.summary": "abc_env.agents.experiments.paper.reporting.summary",
    "abc_env.train.heldout": "abc_env.agents.experiments.heldout",
    "abc_env.train.algorithms": "abc_env.train.sb3.algorithms",
    "abc_env.train.masking": "abc_env.train.sb3.masking",
    "abc_env.train.ppo": "abc_env.train.sb3.trainer",
    "abc_env.train.run_files": "abc_env.train.sb3.run_files",
    "abc_env.train.imitation": "abc_env.train.sb3.imitation",
    "abc_env.train.vec_env": "abc_env.train.envs.vec_env",
    "abc_env.train.workers": "abc_env.train.envs.workers",
    "abc_env.train.world_copy": "abc_env.train.envs.world_copy",
    "abc_env.train.curriculum": "abc_env.train.envs.curriculum",
}
"""Old dotted module path -> new one (a moved package's submodules follow it)."""


def _new_name(fullname: str) -> str | None:
    """The new path of ``fullname``, or None when it was not moved."""
    if fullname in MOVED:
        return MOVED[fullname]
    parent, _, child = fullname.rpartition(".")
    if parent in MOVED:
        return f"{MOVED[parent]}.{child}"
    return None


class _Alias(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds an old path and loads it as the already imported new module."""

    def find_spec(
        self, fullname: str, path: object = None, target: object = None
    ) -> importlib.machinery.ModuleSpec | None:
        new = _new_name(fullname)
        if new is None:
            return None
        return importlib.machinery.ModuleSpec(fullname, self, is_package=False)

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        new = _new_name(spec.name)
        assert new is not None
        warnings.warn(
            f"{spec.name} moved to {new}; the old path goes in the next release",
            DeprecationWarning,
            stacklevel=2,
        )
        return importlib.import_module(new)

    def exec_module(self, module: ModuleType) -> None:
        """Nothing to run: the new module is already executed."""


def install() -> None:
    """Put the finder last on ``sys.meta_path`` (once): real modules are found first."""
    if not any(isinstance(finder, _Alias) for finder in sys.meta_path):
        sys.meta_path.append(_Alias())
