"""The contact-safe mixing task (thesis §3.3.3): the toy arm stirring particles in a bowl.

``scene`` (MJCF: bowl, particles, settling), ``env`` (``trmbrl/Mixing-v0``), ``task``
(:func:`~trmbrl.tasks.mixing.task.make_mixing`; state, objective and arm are the toy
task's), ``metrics`` (Figs. 3.6-3.8), ``experiments`` (``fig3_6``-``fig3_8``) and ``claims``
(the §3.3.3 claims tested across sweeps).
"""
