"""Distance fields over the map.

Geodesic (obstacle-aware) distance to each goal, computed by a bucketed Dijkstra
(:mod:`~abc_env.agents.fields.dijkstra`). Imports :mod:`abc_env.scenarios` and
:mod:`abc_env.world`; nothing else of the agents.
"""
