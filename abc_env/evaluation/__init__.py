"""Run policies on scenarios for paired seeds, record trajectories, compute the metrics.

Agent-agnostic: a policy is anything that follows :class:`abc_env.policy.Policy`. Two
optional members are read if present after each ``act`` call: ``last_evaluations``
(int), the objective evaluations the policy spent on that step (swarm planners), and
``step_stats()`` (-> ``Mapping[str, float | None]``), any per-step numbers the policy
measures; each is averaged over the steps into the record's ``step_stats``.

Runs are independent tasks ``(policy, scenario, run)`` played with seed ``seed + run``
(the same seeds for every policy and scenario, so results pair up). Each run gets a
fresh policy (a factory is called, an instance is deep-copied), so a run's numbers do
not depend on which runs came before it or on which process played it: the results
are identical for any ``workers`` and for the local and Ray backends. Only the timing
fields (:data:`TIMING_FIELDS`) vary.

One job per module:

- :mod:`~abc_env.evaluation.episode`: play one episode and keep its trajectory;
- :mod:`~abc_env.evaluation.records`: one run's record (identity, metrics, trajectory);
- :mod:`~abc_env.evaluation.tasks`: the runs of an evaluation as self-contained tasks;
- :mod:`~abc_env.evaluation.runners`: play many tasks (this process, processes, Ray);
- :mod:`~abc_env.evaluation.evaluator`: :func:`evaluate`, resumable;
- :mod:`~abc_env.evaluation.results`: the aggregates and AUTD curves;
- :mod:`~abc_env.evaluation.record_files`: the JSON-lines log and CSV tables.
"""

from abc_env.evaluation.episode import Episode, play_episode
from abc_env.evaluation.evaluator import evaluate
from abc_env.evaluation.record_files import RecordLog, read_jsonl, write_csv
from abc_env.evaluation.records import (
    SCALAR_FIELDS,
    TIMING_FIELDS,
    episode_record,
    run_key,
    scenario_digest,
)
from abc_env.evaluation.results import EvaluationResults
from abc_env.evaluation.runners import (
    ProcessRunner,
    RayRunner,
    Runner,
    SequentialRunner,
    WorkerDied,
    make_runner,
)
from abc_env.evaluation.tasks import PolicyLike, RunTask, ScenariosLike

__all__ = [
    "SCALAR_FIELDS",
    "TIMING_FIELDS",
    "Episode",
    "EvaluationResults",
    "PolicyLike",
    "ProcessRunner",
    "RayRunner",
    "RecordLog",
    "RunTask",
    "Runner",
    "ScenariosLike",
    "SequentialRunner",
    "WorkerDied",
    "episode_record",
    "evaluate",
    "make_runner",
    "play_episode",
    "read_jsonl",
    "run_key",
    "scenario_digest",
    "write_csv",
]
