"""The optimizers: minimize a batch objective over a box.

One base run (:mod:`~abc_env.agents.optimizers.base`); ABC, DE and PSO supply their own
steps, with their compiled kernels and loops. They know nothing of robots.
"""
