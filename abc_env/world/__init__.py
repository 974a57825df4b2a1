"""The simulated world.

pymunk physics (the only user of pymunk), planar geometry and the frozen
:class:`~abc_env.world.view.WorldView` that planners read. Imports
:mod:`abc_env.scenarios` only for the scenario type.
"""
