"""The environments.

The PettingZoo parallel env, the Gymnasium centralized env, their wrappers, actions,
observations (and their compiled kernels), rewards and infos. Imports :mod:`abc_env.world`
and :mod:`abc_env.scenarios`; never ``abc_env.agents`` or ``abc_env.train``.
"""
