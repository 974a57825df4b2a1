"""The centralized planners and their swarm-scale mechanisms.

:class:`~abc_env.agents.planning.planners.SwarmPlanner` (ABC, DE, PSO as policies), group
decomposition, deadlock escape fields and the warm start. Imports the objective, the
optimizers and the fields.
"""
