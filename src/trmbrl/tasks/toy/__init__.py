"""The toy task (thesis §3.3.2): a 2-DoF horizontal arm tracking a 0.1 m circle.

``arm`` (link lengths, kinematics), ``env`` (``trmbrl/ToyArm-v0``, ``toy_arm.xml``),
``objective`` (Eq. 3.9 circle tracking, the tracking-error metric), ``task``
(:func:`~trmbrl.tasks.toy.task.make_toy`) and ``experiments`` (``toy_tracking``).
"""
