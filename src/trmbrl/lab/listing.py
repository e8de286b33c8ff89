"""``trmbrl list``: the registered experiments and environments, without importing them.

Without ``--verbose`` this reads only the registry's explicit list and the env ids, so it
starts in a fraction of a second (no tyro, JAX, MuJoCo or experiment module).
"""

from __future__ import annotations

from rich.console import Console
from rich.table import Table
from rich.text import Text

from trmbrl.lab import registry
from trmbrl.lab.config import field_docs

console = Console()
#: Seeds per setting of a sweep when neither ``--seeds`` nor the experiment says.
DEFAULT_SEEDS = 20


def _cells(*texts: str) -> list[Text]:
    """Table cells shown as written: units like ``[m]`` are not rich markup."""
    return [Text(str(t)) for t in texts]


def list_experiments(verbose: bool = False) -> None:
    """Print the registered experiments (with their fields if ``verbose``) and environments.

    Without ``verbose`` nothing is imported: names, descriptions and modules come from the
    registry's explicit list.
    """
    table = Table(title="experiments")
    if verbose:
        for col in ("name", "description", "config", "environment"):
            table.add_column(col)
        for name in registry.names():
            exp = registry.get(name)
            table.add_row(*_cells(name, exp.description, exp.config_cls.__name__, exp.env_id or "-"))
    else:
        for col in ("name", "description", "module"):
            table.add_column(col)
        for name, (module, description) in sorted(registry.EXPERIMENTS.items()):
            table.add_row(*_cells(name, description, module))
    console.print(table)
    for module, error in sorted(registry.LOAD_ERRORS.items()):
        console.print(f"[red]could not import {module}:[/red] {error}", highlight=False)
    if verbose:
        for name in registry.names():
            cls = registry.get(name).config_cls
            fields = Table(title=f"{name}: {cls.__name__}")
            for col in ("field", "default", "description"):
                fields.add_column(col)
            docs, default = field_docs(cls), cls()
            for f in cls.__dataclass_fields__:
                fields.add_row(*_cells(f, repr(getattr(default, f)), docs.get(f, "")))
            console.print(fields)
            exp = registry.get(name)
            if exp.default_grid:
                console.print(
                    f"  default sweep: --seeds {exp.default_seeds or DEFAULT_SEEDS} "
                    f"--grid {' '.join(exp.default_grid)}",
                    highlight=False,
                )
    from trmbrl.envs import ENV_IDS

    envs = Table(title="environments (gymnasium.make)")
    envs.add_column("id")
    envs.add_column("entry point")
    for env_id, entry in ENV_IDS.items():
        envs.add_row(*_cells(env_id, entry))
    console.print(envs)
