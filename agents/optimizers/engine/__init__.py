"""How an optimizer's run executes: its compiled steps and the loops that drive them.

Every step is a numba kernel with one contract, ``kernel(*bound, clock, costs) -> rows``
(:mod:`~abc_env.agents.optimizers.engine.kernel_base`); ABC's phases are in
``abc_kernels``, DE's, PSO's and random search's in ``kernels``. :func:`loop.drive`
calls a kernel from Python and scores each batch of rows with any objective;
``fused_loop`` runs kernel and heading objective together in compiled code. The modules
here import numba, numpy and :mod:`abc_env.agents.objective.evaluate_kernels`; the
optimizers (:mod:`abc_env.agents.optimizers`) import them, never the reverse.
"""
