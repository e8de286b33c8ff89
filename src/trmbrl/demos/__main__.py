"""``make run``: the short demo of the main job, a few minutes on 2 cores.

1. :mod:`trmbrl.demos.model` — fit an LGM-FF to a pendulum and propagate a belief by exact
   moment matching against the true system (``out/model_demo.png``).
2. :mod:`trmbrl.demos.mixing` — contact-safe MBRL on the mixing task at a reduced size:
   fixed vs uncertainty-aware control space, plots, force/speed maps over the bowl, a video
   of the last trial and the key numbers (``out/mixing_demo/``).
"""

from __future__ import annotations

import os
import sys

os.environ.setdefault("MUJOCO_GL", "egl")


def main(argv=None) -> None:
    from trmbrl.demos import mixing as mixing_demo
    from trmbrl.demos import model as model_demo

    argv = sys.argv[1:] if argv is None else argv
    model_demo.main([])
    mixing_demo.main(argv)


if __name__ == "__main__":
    main()
