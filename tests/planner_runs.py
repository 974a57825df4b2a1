"""Shared by the tests that compare the headings two code paths send."""

import abc_env


def sent_headings(planner, steps: int, scenario: str = "paper_o8", seed: int = 5) -> list:
    """The sorted ``(agent, heading bytes)`` of each of ``steps`` steps of ``planner``.

    It plays ``scenario`` with 10 robots from ``seed``, reset with that seed.
    """
    env = abc_env.parallel_env(scenario=scenario, n_robots=10)
    observations, _ = env.reset(seed=seed)
    planner.reset(env.unwrapped.scenario, seed)
    sent = []
    for _ in range(steps):
        actions = planner.act(observations, env.unwrapped.world_view())
        sent.append(sorted((agent, a.tobytes()) for agent, a in actions.items()))
        observations, *_ = env.step(actions)
    return sent
