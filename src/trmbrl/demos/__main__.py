"""``make run``: the short demo of the main job, a few minutes on 2 cores.

1. :mod:`trmbrl.demos.pendulum` — Gymnasium's ``Pendulum-v1`` swing-up learnt from scratch
   (one seed, the ``pendulum`` experiment's defaults): interactions to success, a plot of
   cost and |θ| against interactions and a video (``out/pendulum_demo/``).
2. :mod:`trmbrl.demos.model` — fit an LGM-FF to a pendulum and propagate a belief by exact
   moment matching against the true system (``out/model_demo.png``).
3. :mod:`trmbrl.demos.mixing` — contact-safe MBRL on the mixing task at a reduced size:
   fixed vs uncertainty-aware control space, plots, force/speed maps over the bowl, a video
   of the last trial and the key numbers (``out/mixing_demo/``).

Arguments are passed to the mixing demo.
"""

from __future__ import annotations

import sys


def main(argv=None) -> None:
    from trmbrl import compilation_cache

    compilation_cache.enable()
    from trmbrl.demos import mixing as mixing_demo
    from trmbrl.demos import model as model_demo
    from trmbrl.demos import pendulum as pendulum_demo

    argv = sys.argv[1:] if argv is None else argv
    pendulum_demo.main([])
    model_demo.main([])
    mixing_demo.main(argv)


if __name__ == "__main__":
    main()
