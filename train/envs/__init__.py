"""Training environments: the slot VecEnv, its workers, world copies and the curriculum."""
