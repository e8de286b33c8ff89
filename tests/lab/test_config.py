"""Typed configs: strict loading, dotted overrides, field docs, registry checks."""

from __future__ import annotations

import json
from dataclasses import dataclass

import pytest

from trmbrl.errors import ConfigError
from trmbrl.lab import registry
from trmbrl.lab.config import (
    config_from_dict,
    config_to_dict,
    field_docs,
    flat_keys,
    replace_fields,
    undocumented_fields,
)


@dataclass(frozen=True)
class Inner:
    horizon: int = 3
    """Planning horizon H [steps]."""
    widths: tuple[float, ...] = (0.1, 0.2)
    """Widths [m]."""


@dataclass(frozen=True)
class Outer:
    learning_rate: float = 1e-2
    """Step size [-]."""
    planner: Inner = Inner()
    """Planner settings."""
    name: str = "x"
    """A name."""


@dataclass(frozen=True)
class Undocumented:
    documented: int = 1
    """Yes."""
    bare: int = 2


@dataclass
class NotFrozen:
    a: int = 1
    """A."""


def test_json_round_trip_is_exact():
    cfg = Outer(learning_rate=0.5, planner=Inner(horizon=7, widths=(1.0,)))
    text = json.dumps(config_to_dict(cfg))
    assert config_from_dict(Outer, json.loads(text)) == cfg


def test_unknown_key_names_it_suggests_and_lists_valid_keys():
    # The safe-control-gym anti-example: a misspelled key must never pass silently.
    with pytest.raises(ConfigError) as err:
        config_from_dict(Outer, {"learing_rate": 0.1})
    msg = str(err.value)
    assert "'learing_rate'" in msg and "Did you mean 'learning_rate'" in msg
    assert "Valid keys: learning_rate, name, planner" in msg


def test_unknown_nested_key_is_rejected_with_its_path():
    with pytest.raises(ConfigError, match=r"Outer\.planner.*Valid keys: horizon, widths"):
        config_from_dict(Outer, {"planner": {"horizn": 4}})


def test_int_in_json_for_float_field_becomes_float():
    cfg = config_from_dict(Outer, {"learning_rate": 1})
    assert isinstance(cfg.learning_rate, float) and cfg.learning_rate == 1.0


def test_replace_fields_dotted_and_dashed():
    cfg = replace_fields(Outer(), {"planner.horizon": 9, "learning-rate": 0.3})
    assert cfg == Outer(learning_rate=0.3, planner=Inner(horizon=9))
    assert Outer().planner.horizon == 3  # the original is untouched (frozen copies)
    with pytest.raises(ConfigError, match="Did you mean 'horizon'"):
        replace_fields(Outer(), {"planner.horizonn": 1})


def test_flat_keys_and_docs():
    assert flat_keys(Outer) == ["learning_rate", "planner.horizon", "planner.widths", "name"]
    assert field_docs(Inner) == {"horizon": "Planning horizon H [steps].", "widths": "Widths [m]."}
    assert undocumented_fields(Outer) == []
    assert undocumented_fields(Undocumented) == ["bare"]


def test_registry_rejects_bad_config_classes():
    with pytest.raises(ConfigError, match="without a docstring: \\['bare'\\]"):
        registry.register("bad_undocumented", Undocumented, description="x")
    with pytest.raises(ConfigError, match="frozen"):
        registry.register("bad_unfrozen", NotFrozen, description="x")


def test_every_registered_config_is_documented_and_builds_with_defaults():
    for name in registry.names():
        exp = registry.get(name)
        assert undocumented_fields(exp.config_cls) == [], name
        default = exp.config_cls()
        assert config_from_dict(exp.config_cls, config_to_dict(default)) == default


def test_unknown_experiment_lists_registered_ones():
    with pytest.raises(ConfigError, match="Did you mean 'demo_quadratic'.*Valid keys: .*demo_quadratic"):
        registry.get("demo_quadratik")


def test_a_broken_experiment_module_is_reported_not_hidden(monkeypatch):
    monkeypatch.setattr(registry, "_loaded", False)
    monkeypatch.setattr(registry, "LOAD_ERRORS", {})
    monkeypatch.setattr(registry, "experiment_modules", lambda: ["trmbrl.lab._no_such_module"])
    monkeypatch.setattr(registry.importlib.metadata, "entry_points", lambda group: [])
    with pytest.raises(ConfigError, match="failed to import: trmbrl.lab._no_such_module"):
        registry.get("not_registered_anywhere")
    assert "demo_quadratic" in registry.names()  # the modules that did import still count


def test_builtin_experiment_modules_are_discovered():
    modules = registry.experiment_modules()
    assert "trmbrl.lab.demo_quadratic" in modules and "trmbrl.tasks.toy.experiments" in modules
    assert not any(m.endswith((".sweep", ".video", ".registry")) for m in modules)
