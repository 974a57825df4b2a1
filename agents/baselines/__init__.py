"""Baselines beside the optimizers: the greedy planner and ORCA (the RVO2 library)."""
