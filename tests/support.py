"""Load a test helper or a script by its path.

The suite runs under ``--import-mode=importlib``, so the test folders are not packages on
``sys.path``; shared helpers (``planning/linear_gaussian.py``) and the scripts under
``scripts/`` are loaded from their files instead.
"""

import importlib.util
from pathlib import Path
from types import ModuleType

TESTS = Path(__file__).resolve().parent
SCRIPTS = TESTS.parent / "scripts"


def load_module(path: Path) -> ModuleType:
    """Execute the Python file at ``path`` as a fresh module named after its stem."""
    spec = importlib.util.spec_from_file_location(path.stem, path)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot load a module from {path}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
