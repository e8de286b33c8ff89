"""Gymnasium's own control tasks learnt from scratch with trmbrl (thesis §5.2's recipe).

Each environment is the unmodified Gymnasium one (``gym.make``); trmbrl adds only the three
task-relevant pieces of §5.2 - a state reformulation, an objective and a control space -
in one folder per environment:

- :mod:`.pendulum`: ``Pendulum-v1`` swing-up, x = [sin θ, cos θ, θ̇];
- :mod:`.mountain_car`: ``MountainCarContinuous-v0`` with an action repeat;
- :mod:`.reacher`: ``Reacher-v5``; the model learns the arm, the objective reads the target.

Every environment step counts as an interaction, random exploration included
(:mod:`.interactions`).
"""
