"""Experiments: the paper suite and the held-out sweeps."""
