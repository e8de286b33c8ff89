"""``MountainCarContinuous-v0`` with an action repeat of 5: state, objective, task."""
