"""The ``make run`` demos: ``python -m trmbrl.demos`` runs the Pendulum-v1 demo, the model
demo, then the mixing demo."""
