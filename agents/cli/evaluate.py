"""``evaluate-agents``: compare agents on scenarios, or run the paper's experiments.

With no arguments it plays ``abc``, ``de``, ``pso`` and ``greedy`` (and ``rl`` when torch
and stable-baselines3 are installed) on ``paper_o4`` with 6 robots, k = 10 runs each
(seeds 0-9) from uniform random initial populations (the paper's randomness, as the
suite; ``--warm-start on`` for the planners' warm start) under the equal-evaluations
protocol (``--protocol``), says so in its first line, prints a table, and writes to
``results/``:

* ``runs.jsonl``: one JSON record per finished run (metrics and trajectory), appended and
  flushed as each run ends; rerunning the same command skips the runs already there;
* ``runs.csv`` (the tidy per-run table) and ``aggregates.csv`` (per agent and scenario,
  with 95 % confidence intervals);
* figures (PDF and PNG; they need the ``viz`` extra): ``map_<scenario>`` with every
  agent's trajectories (as the paper's Fig. 10-11), ``autd_<scenario>`` (AUTD against
  steps by agent, Fig. 9), and ``episode_<scenario>_<agent>.gif``, an animation of run 0.

Agents are the rows of :data:`agents.registry.AGENTS`, any ``module:Class`` Policy, or
names installed packages register in the ``abc_env.agents`` entry-point group; every
option of an agent (:func:`agents.registry.agent_options`) can be set with
``--set NAME=VALUE``. ``--suite paper`` instead plays the paper's sweeps (Fig. 4-11,
speed 12, k = 10) and writes ``report.md`` beside the figures; see
:mod:`abc_env.agents.experiments.paper`.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.metadata
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from abc_env.agents.cli.registry import (
    AGENTS,
    AgentFactory,
    agent_factory,
    agent_options,
    default_selection,
    parse_option,
)
from abc_env.agents.objective.config import GOAL_METRICS
from abc_env.agents.optimizers.base import EQUAL_EVALUATIONS, PROTOCOLS
from abc_env.evaluation import RecordLog, evaluate, write_csv
from abc_env.evaluation.outputs import format_table, write_figures
from abc_env.scenarios.files import BUILTIN_SCENARIOS, load_scenario
from abc_env.scenarios.scenario import Scenario

__all__ = ["build_parser", "main"]

DEFAULT_SCENARIO = "paper_o4"
DEFAULT_ROBOTS = 6
VIZ_HINT = "figures need the viz extra (pip install 'abc_env[viz]')"

EXAMPLES = """examples:
  evaluate-agents
  evaluate-agents --agents abc,greedy --scenario paper_o8 --robots 10 --runs 5
  evaluate-agents --agents abc --set c_team=100 --set c_obs=5000    # swapped weights
  evaluate-agents --agents abc,de,pso --set n_sources=20 --set population=20 --set swarm=20
  evaluate-agents --agents rl,rl-shield --model runs/ppo_shared/model.zip
  evaluate-agents --agents my_package.module:MyPolicy,greedy
  evaluate-agents --scenario my_map.toml --workers 2 --out results/my_map
  evaluate-agents --suite paper --workers 2
  evaluate-agents --suite paper --backend ray --address auto
"""


def _version() -> str:
    try:
        return importlib.metadata.version("abc_env")
    except importlib.metadata.PackageNotFoundError:
        return "unknown (not installed)"


def _agents_help() -> str:
    """The agents and their ``--set`` options, generated from the registry table."""
    lines = ["agents and their --set options:"]
    for name, spec in AGENTS.items():
        options = ", ".join(agent_options(name)) or "(its extra is not installed here)"
        lines.append(f"  {name:<10} {spec.summary}; options: {options}")
    lines.append("  module:Class   any Policy class, built with no arguments")
    lines.append(f"built-in scenarios: {', '.join(BUILTIN_SCENARIOS)}")
    return "\n".join(lines)


def build_parser() -> argparse.ArgumentParser:
    """The command-line parser of ``evaluate-agents``."""
    parser = argparse.ArgumentParser(
        prog="evaluate-agents",
        description="Compare multi-robot planners on abc_env scenarios (metrics of "
        "Bhattacharjee et al., NaBIC 2011), or reproduce the paper's experiments.",
        epilog=f"{_agents_help()}\n\n{EXAMPLES}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    parser.add_argument(
        "--agents",
        nargs="+",
        metavar="NAME",
        help="agents to compare, comma- or space-separated: built-in names, entry points "
        "of the abc_env.agents group, or module:Class (default: "
        f"{','.join(default_selection()[0])})",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        dest="options",
        help="set an agent option on every selected agent that has it, e.g. c_team=100; "
        "repeatable (options are listed below)",
    )
    parser.add_argument("--model", type=Path, help="the model .zip of rl and rl-shield "
                        "(written by train-rl; default: the shipped one)")  # fmt: skip
    parser.add_argument(
        "--scenario",
        action="append",
        metavar="NAME_OR_FILE",
        help=f"a built-in map or a TOML/JSON file; repeatable (default: {DEFAULT_SCENARIO})",
    )
    parser.add_argument(
        "--robots",
        type=int,
        help=f"keep the first N robots of each scenario (default: {DEFAULT_ROBOTS} on the "
        "default scenario, all robots of a named one)",
    )
    parser.add_argument("--runs", type=int, default=10, help="runs k per agent and scenario")
    parser.add_argument("--seed", type=int, default=0, help="run r uses seed SEED + r")
    parser.add_argument(
        "--budget",
        type=int,
        help="objective evaluations per step for abc/de/pso (default: theirs, 2000)",
    )
    parser.add_argument(
        "--goal-metric", choices=GOAL_METRICS, help="the planners' goal term (default euclidean)"
    )
    parser.add_argument(
        "--warm-start",
        choices=("on", "off"),
        help="planners' initial populations: warm-started guesses (on, beyond the paper) "
        "or uniform random (off, the paper's; the default, also for --suite paper)",
    )
    parser.add_argument(
        "--protocol",
        choices=PROTOCOLS,
        help="what abc/de/pso share per step [recon]: the same objective evaluations "
        "(equal-evaluations, the default) or the same generations/cycles at the same "
        "population (equal-iterations; --set iterations=N, default derived: 19); with "
        "--suite paper, unset means the suite's own choice",
    )
    parser.add_argument("--workers", type=int, default=1, help="parallel processes (or Ray CPUs)")
    parser.add_argument("--out", type=Path, default=Path("results"), help="output directory")
    parser.add_argument("--no-figures", action="store_true", help="skip figures and GIFs")
    parser.add_argument(
        "--suite", choices=("paper",), help="run the paper's experiments and write report.md"
    )
    parser.add_argument(
        "--backend", choices=("local", "ray"), default="local", help="where runs are played"
    )
    parser.add_argument("--address", help="Ray cluster address (with --backend ray)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    return parser


def _selected(args: argparse.Namespace) -> tuple[list[str], list[str]]:
    """The agent names asked for (or the defaults) and notes on defaults left out."""
    names = [n.strip() for item in (args.agents or []) for n in item.split(",") if n.strip()]
    if names:
        return names, []
    defaults, notes = default_selection()
    return list(defaults), notes


def _set_options(
    parser: argparse.ArgumentParser, args: argparse.Namespace, names: Sequence[str]
) -> dict[str, dict[str, Any]]:
    """Per agent name, the ``--set`` and ``--model`` options it takes, parsed to type.

    Exits through ``parser.error`` for malformed text, a value of the wrong type, or an
    option that none of the selected agents has.
    """
    offered = {name: agent_options(name.lower()) for name in names}
    requested: list[tuple[str, str]] = []
    for item in args.options:
        key, equals, text = item.partition("=")
        if not equals or not key.strip():
            parser.error(f"--set: expected NAME=VALUE, got {item!r}")
        requested.append((key.strip(), text))
    if args.model is not None:
        requested.append(("model_path", str(args.model)))
    chosen: dict[str, dict[str, Any]] = {name: {} for name in names}
    for key, text in requested:
        flag = "--model" if key == "model_path" else f"--set {key}"
        takers = [name for name in names if key in offered[name]]
        if not takers:
            parser.error(f"{flag}: no selected agent has the option {key!r} "
                         f"(agents: {', '.join(names)})")  # fmt: skip
        for name in takers:
            try:
                chosen[name][key] = parse_option(key, text, offered[name][key][0])
            except ValueError as error:
                parser.error(f"{flag}: {error}")
    return chosen


def _legacy_options(args: argparse.Namespace) -> dict[str, Any]:
    """``--budget``, ``--goal-metric``, ``--warm-start``, ``--protocol``: planners only.

    None values (flags not given) keep the planner's default.
    """
    return {
        "budget": args.budget,
        "goal_metric": args.goal_metric,
        "warm_start": _warm_start(args),
        "protocol": args.protocol,
    }


def _agents(
    parser: argparse.ArgumentParser, args: argparse.Namespace, names: Sequence[str]
) -> dict[str, AgentFactory]:
    set_options = _set_options(parser, args, names)
    factories: dict[str, AgentFactory] = {}
    for name in names:
        options = dict(set_options[name])
        offered = agent_options(name.lower())
        for key, value in _legacy_options(args).items():
            if key in offered and key not in options:
                options[key] = value
        try:
            factory = agent_factory(name, **options)
        except ValueError as error:
            parser.error(str(error))
        factories[factory.name] = factory
    return factories


def _scenarios(parser: argparse.ArgumentParser, args: argparse.Namespace) -> list[Scenario]:
    names = args.scenario or [DEFAULT_SCENARIO]
    robots = args.robots if args.robots is not None or args.scenario else DEFAULT_ROBOTS
    scenarios = []
    for name in names:
        try:
            scenario = load_scenario(name)
            if robots is not None:
                scenario = scenario.with_robots(robots).replace(name=f"{scenario.name}_n{robots}")
        except ValueError as error:
            parser.error(str(error))
        scenarios.append(scenario)
    labels = [s.name for s in scenarios]
    if len(set(labels)) != len(labels):
        parser.error(f"--scenario: the same scenario name appears twice in {labels}")
    return scenarios


def _warm_start(args: argparse.Namespace) -> bool:
    """``--warm-start``; unset, planners start uniformly at random, as in the paper.

    The comparison's ten seeds then give ten different runs (with the warm start the
    planners' runs differ little: its guesses dominate the colony).
    """
    return args.warm_start == "on"


def _tag(args: argparse.Namespace) -> str:
    """The configuration label of every record (part of a run's key).

    The planner flags, then ``--set`` and ``--model``: a rerun with other options plays
    its runs again instead of reusing the records of another configuration.
    """
    budget = "default" if args.budget is None else args.budget
    warm_text = "on" if _warm_start(args) else "off"
    extra = sorted(item.strip() for item in args.options)
    if args.model is not None:
        extra.append(f"model={args.model}")
    protocol = "" if args.protocol is None else f";protocol={args.protocol}"
    return (
        f"budget={budget};goal_metric={args.goal_metric or 'euclidean'};warm_start={warm_text}"
        + protocol
        + "".join(f";{item}" for item in extra)
    )


def _headline(
    factories: dict[str, AgentFactory], scenarios: Sequence[Scenario], args: argparse.Namespace
) -> str:
    """The first output line: what is compared, on what, with which randomness."""
    maps = ", ".join(f"{s.name} ({s.n_robots} robots)" for s in scenarios)
    if _warm_start(args):
        start = "warm-started initial populations (beyond the paper); --warm-start off to change"
    else:
        start = "uniform random initial populations (the paper's); --warm-start on to change"
    protocol = args.protocol or EQUAL_EVALUATIONS
    start = start.replace("; --warm", f", protocol {protocol}; --warm")
    return f"evaluate-agents: {', '.join(factories)} on {maps}, k = {args.runs} seeds, {start}"


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``evaluate-agents`` with ``argv`` (default: the process's arguments).

    Returns:
        The exit status (0 on success, figures skipped for want of matplotlib
        included; argument errors exit with status 2).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.runs < 1:
        parser.error("--runs: must be >= 1")
    if args.workers < 1:
        parser.error("--workers: must be >= 1")
    if args.address and args.backend != "ray":
        parser.error("--address needs --backend ray")
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    if args.suite == "paper":
        return _run_suite(parser, args, out)
    names, notes = _selected(args)
    factories = _agents(parser, args, names)
    scenarios = _scenarios(parser, args)
    print(_headline(factories, scenarios, args), flush=True)
    with RecordLog(out / "runs.jsonl") as log:
        results = evaluate(
            factories,
            {s.name: s for s in scenarios},
            runs=args.runs,
            seed=args.seed,
            workers=args.workers,
            backend=args.backend,
            address=args.address,
            done=log.records,
            on_record=log,
            progress=not args.quiet,
            tag=_tag(args),
        )
    print(format_table(results))
    write_csv(out / "runs.csv", results.table())
    write_csv(out / "aggregates.csv", results.aggregates())
    figures = not args.no_figures
    if figures:
        try:
            write_figures(results, out)
        except ImportError as error:  # a core install: no matplotlib / pygame / pillow
            figures = False
            notes.insert(0, f"no figures: {VIZ_HINT}; {error}")
    print(f"\nwrote {out}/runs.jsonl, runs.csv, aggregates.csv" + (", figures" if figures else ""))
    if notes:
        print("note: " + "; ".join(notes))
    return 0


def _run_suite(parser: argparse.ArgumentParser, args: argparse.Namespace, out: Path) -> int:
    from abc_env.agents.experiments.paper import SuiteConfig, run_paper_suite
    from abc_env.agents.experiments.paper.reporting.report import screen_part

    if args.agents or args.scenario or args.robots is not None:
        parser.error(
            "--suite paper plays its own agents and scenarios; drop --agents/--scenario/--robots"
        )
    set_options = _set_options(parser, args, ("abc", "de", "pso"))
    if any("protocol" in options for options in set_options.values()):
        parser.error("--set protocol: with --suite paper, use --protocol")
    # The suite plays each of its protocols itself: the factories carry none.
    shared = {k: v for k, v in _legacy_options(args).items() if k != "protocol"}
    policies = {
        name.upper(): agent_factory(name, **{**shared, **set_options[name]})
        for name in ("abc", "de", "pso")
    }
    results, report = run_paper_suite(
        policies,
        out,
        SuiteConfig(runs=args.runs, seed=args.seed, **_suite_protocols(parser, args)),
        workers=args.workers,
        backend=args.backend,
        address=args.address,
        tag=_tag(args),
        figures=not args.no_figures,
        progress=not args.quiet,
    )
    print(screen_part(report.read_text()))
    print(f"\n{len(results.records)} episodes; report: {report}")
    return 0


def _suite_protocols(parser: argparse.ArgumentParser, args: argparse.Namespace) -> dict:
    """``--protocol`` for the suite's config: ``{"protocols": (protocol,)}``.

    Empty (the suite's own default, both protocols) when the flag is not given.
    """
    from abc_env.agents.experiments.paper import SuiteConfig

    if args.protocol is None:
        return {}
    if "protocols" not in {f.name for f in dataclasses.fields(SuiteConfig)}:
        parser.error("--protocol: this suite has no protocols setting")
    return {"protocols": (args.protocol,)}


if __name__ == "__main__":
    sys.exit(main())
