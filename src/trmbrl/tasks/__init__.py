"""One folder per task (thesis §5.2): env (+ MJCF), state, objective, control space, the
:class:`~trmbrl.learning.Task`, metrics and experiments.

- ``toy``: the 2-DoF horizontal arm tracking a circle (§3.3.2);
- ``mixing``: the same arm stirring particles in a bowl (§3.3.3, Figs. 3.6-3.8);
- ``biped``: the spring-loaded planar biped (ch. 4), two phases (DS/SS).

Nothing is imported here, so loading one task never loads another's simulator.
"""
