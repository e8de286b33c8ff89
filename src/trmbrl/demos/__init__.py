"""The ``make run`` demos: ``python -m trmbrl.demos`` runs the model demo, then the mixing demo."""
