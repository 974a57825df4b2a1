"""Distance fields over the map.

Geodesic (obstacle-aware) distance to each goal, computed by a bucketed Dijkstra
(:mod:`~abc_env.agents.fields.dijkstra`). Imports :mod:`abc_env.scenarios`,
:mod:`abc_env.world` and the compiled helpers of :mod:`abc_env.agents.arithmetic`;
nothing else of the agents.
"""
