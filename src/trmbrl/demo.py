"""``make run``: the short demo of the current main job.

For now it runs the model demo (:mod:`trmbrl.model_demo`): fit an LGM-FF, propagate a
belief by exact moment matching, and plot it against the true system.
"""

from trmbrl.model_demo import main

if __name__ == "__main__":
    main()
