"""Bad input to the LGM-FF gets the project's own errors, never a raw traceback (issue 16).

Each case failed before the fix with a JSONDecodeError, AttributeError, KeyError, TypeError,
a silent NaN model, or a silent load of an edited file.
"""

from __future__ import annotations

import json

import jax
import numpy as np
import pytest

from trmbrl.errors import ConfigError, ModelFileError, NonFiniteError, TrmbrlError
from trmbrl.models.lgmff import LGMFF


@pytest.fixture(scope="module")
def data():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(40, 3))
    return X, np.sin(X[:, :2])


@pytest.fixture(scope="module")
def saved(tmp_path_factory, data):
    model = LGMFF.fit(*data, num_frequencies=4)
    path = tmp_path_factory.mktemp("model") / "m.npz"
    model.save(path)
    with np.load(path) as f:
        return model, {k: f[k] for k in f.files}


# ---------------------------------------------------------------------------- fit and predict
@pytest.mark.parametrize(
    "case, kwargs, error, words",
    [
        ("huge", dict(scale=1e300), NonFiniteError, "overflows"),
        ("complex", dict(shift=1j), ConfigError, "real numbers"),
        ("fractional n", dict(num_frequencies=2.5), ConfigError, "2.5"),
        ("bool n", dict(num_frequencies=True), ConfigError, "True"),
        ("string key", dict(key="seed"), ConfigError, "'seed'"),
        ("negative key", dict(key=-1), ConfigError, "-1"),
    ],
)
def test_fit_rejects_bad_input_by_name(data, case, kwargs, error, words):
    X, Y = data
    X = X * kwargs.pop("scale", 1.0) + kwargs.pop("shift", 0.0)
    with pytest.raises(error, match=words):
        LGMFF.fit(X, Y, **{"num_frequencies": 4, **kwargs})


def test_an_int_key_is_the_same_as_jax_random_key(data):
    a = LGMFF.fit(*data, num_frequencies=4, key=3)
    b = LGMFF.fit(*data, num_frequencies=4, key=jax.random.key(3))
    np.testing.assert_array_equal(np.asarray(a.predictive.weights), np.asarray(b.predictive.weights))


def test_predict_validates_at_the_host_boundary(saved):
    model, _ = saved
    x = np.zeros(3)
    x[1] = np.nan
    with pytest.raises(NonFiniteError, match=r"x\[1\] is nan"):
        model.predict(x)
    # inside jit the check is skipped (tracers), and a finite input still works there
    mean, _ = jax.jit(lambda z: model.predict(z))(np.zeros(3))
    assert np.all(np.isfinite(np.asarray(mean)))


def test_a_model_with_zero_input_scale_is_refused(saved, data):
    import dataclasses

    model, _ = saved
    broken = dataclasses.replace(model, x_std=np.zeros(3))
    with pytest.raises(ConfigError, match=r"x_std\[0\] = 0.0"):
        broken.update(*data)


# ---------------------------------------------------------------------------- model files
def _header(contents):
    return json.loads(str(contents["header"]))


def _with_header(contents, **changes):
    h = _header(contents)
    for k, v in changes.items():
        if v is _DROP:
            h.pop(k)
        else:
            h[k] = v
    return {**contents, "header": np.array(json.dumps(h))}


_DROP = object()


def _edit(contents, name, fn, keep_digest=False):
    out = {**contents, name: fn(contents[name])}
    return out if keep_digest else _with_header(out, digest=_DROP)


HEADERS = {
    "not json": lambda c: {**c, "header": np.array("{not json")},
    "a list": lambda c: {**c, "header": np.array("[1, 2]")},
    "a number": lambda c: {**c, "header": np.array(5)},
    "no state_dim": lambda c: _with_header(c, state_dim=_DROP),
    "state_dim a string": lambda c: _with_header(c, state_dim="2"),
    "state_dim zero": lambda c: _with_header(c, state_dim=0),
    "shared a string": lambda c: _with_header(c, shared="yes"),
    "delta null": lambda c: _with_header(c, delta=None),
    "digest a number": lambda c: _with_header(c, digest=7),
    "wrong version": lambda c: _with_header(c, version=99),
}


@pytest.mark.parametrize("case", sorted(HEADERS))
def test_every_malformed_header_is_a_model_file_error(tmp_path, saved, case):
    _, contents = saved
    path = tmp_path / "bad.npz"
    np.savez(path, **HEADERS[case](contents))
    with pytest.raises(ModelFileError):
        LGMFF.load(path)


EDITS = {
    # caught by the digest
    "delta flipped": lambda c: _with_header(c, delta=not _header(c)["delta"]),
    "weights scaled": lambda c: _edit(c, "predictive.weights", lambda a: a * 1.5, keep_digest=True),
    # digest removed: caught by recomputing the posterior from the statistics
    "weights scaled, no digest": lambda c: _edit(c, "predictive.weights", lambda a: a * 1.5),
    "weight_cov scaled, no digest": lambda c: _edit(c, "predictive.weight_cov", lambda a: a * 1.01),
    "phi_y shifted, no digest": lambda c: _edit(c, "phi_y", lambda a: a + 1.0),
    "x_std zero, no digest": lambda c: _edit(c, "x_std", np.zeros_like),
    "noise negative, no digest": lambda c: _edit(c, "noise", lambda a: -a),
    "count zero, no digest": lambda c: _edit(c, "count", lambda a: np.zeros_like(a)),
}


@pytest.mark.parametrize("case", sorted(EDITS))
def test_an_edited_file_does_not_load_silently(tmp_path, saved, case):
    _, contents = saved
    path = tmp_path / "edited.npz"
    np.savez(path, **EDITS[case](contents))
    with pytest.raises(ModelFileError):
        LGMFF.load(path)


def test_a_file_without_digest_but_consistent_still_loads_exactly(tmp_path, saved):
    model, contents = saved
    path = tmp_path / "old.npz"
    np.savez(path, **_with_header(contents, digest=_DROP))
    back = LGMFF.load(path)
    for k in ("weights", "weight_cov", "weight_root"):
        np.testing.assert_array_equal(np.asarray(getattr(back.predictive, k)), getattr(model.predictive, k))


def test_errors_are_trmbrl_errors():
    assert issubclass(ModelFileError, TrmbrlError) and issubclass(ConfigError, TrmbrlError)
