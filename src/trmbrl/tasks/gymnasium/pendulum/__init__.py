"""``Pendulum-v1`` learnt from scratch: state, objective, control space, task, metrics."""
