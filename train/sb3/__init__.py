"""Training with stable-baselines3.

PPO and SAC, action masking, run files, imitation and the ``train-rl`` command.
"""
