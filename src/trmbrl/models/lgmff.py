"""The Fourier-featured linear Gaussian model (LGM-FF), thesis Eq. (2.5)-(2.9).

One Bayesian linear regression per output dimension i on random Fourier features Φ_i:

    A_i = σ_{n,i}⁻² Σ_t Φ_i(x̃_t)Φ_i(x̃_t)ᵀ + λ_i I_M,        w_i = σ_{n,i}⁻² A_i⁻¹ Σ_t Φ_i(x̃_t) y_{t,i}

(Eq. (2.8)-(2.9), with the training feature matrix as SPEC.md §6 reads them), giving the
predictive mean w_iᵀΦ_i(x̃*) and variance Φ_i(x̃*)ᵀA_i⁻¹Φ_i(x̃*) (Eq. (2.6)-(2.7)). The variance
is evaluated as ‖R_iΦ_i‖², R_i = σ_n Λ^{-1/2}Vᵀ from the eigendecomposition S_i = VΛVᵀ
(S_i = σ²A_i): its rows are orthogonal with norms ≤ s_f, so float32 keeps variances of
1e-10 that Φᵀ(A⁻¹Φ) loses to cancellation against entries of A⁻¹ near 1e3.
λ_i = 1/s_f,i² is the prior weight precision, so the model approximates a GP with kernel
s_f²(1 + k_SE). Inputs and targets are normalised inside the model; every public method
takes and returns user units.

The model keeps the sufficient statistics ΣΦΦᵀ, ΣΦy, Σy² and N, so :meth:`LGMFF.update`
adds samples exactly without refitting hyperparameters. Fitting runs in float64 (inside
``jax.enable_x64``) because the Gram matrix spans eigenvalues from σ²λ up to N.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from trmbrl.errors import (
    NonFiniteError,
    ShapeError,
    check_finite,
)
from trmbrl.models import moments, persistence
from trmbrl.models.evidence import features_normalised
from trmbrl.models.features import affine_frequencies, draw_base_frequencies, feature_map
from trmbrl.models.hyperfit import FitOptions, fit_hyperparameters, padded
from trmbrl.models.lgmff_inputs import as_key, check_belief, check_parameters, validate_data

_STD_FLOOR = 1e-9  # below this an input/output is constant and is left unscaled


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class LGMFF:
    """A fitted LGM-FF dynamics model, a JAX pytree (arrays are leaves).

    Build one with :meth:`LGMFF.fit`. Pass it as an ordinary argument to jitted code:
    refits and updates keep every shape, so nothing recompiles.

    Attributes (normalised units unless stated):
        omega: fixed base draws Ω, shape (G, n, Din); G = D per-output, 1 shared.
        lengthscales: ℓ, shape (G, Din). noise: σ_n, shape (D,). signal: s_f, shape (D,).
        x_mean, x_std: input normalisation, shape (Din,), user units.
        y_mean, y_std: target normalisation, shape (D,), user units.
        gram: Σ ΦΦᵀ, shape (G, M, M). phi_y: Σ Φy, shape (D, M). yty: Σ y², shape (D,).
        count: number of samples N, shape ().
        predictive: the derived arrays used by prediction and moment matching.
    """

    omega: jax.Array
    lengthscales: jax.Array
    noise: jax.Array
    signal: jax.Array
    x_mean: jax.Array
    x_std: jax.Array
    y_mean: jax.Array
    y_std: jax.Array
    gram: jax.Array
    phi_y: jax.Array
    yty: jax.Array
    count: jax.Array
    predictive: moments.Predictive
    state_dim: int = field(metadata=dict(static=True), default=0)
    control_dim: int = field(metadata=dict(static=True), default=0)
    shared: bool = field(metadata=dict(static=True), default=False)
    delta: bool = field(metadata=dict(static=True), default=False)

    # ------------------------------------------------------------------ construction
    @classmethod
    def fit(
        cls,
        X,
        Y,
        *,
        num_frequencies: int = 32,
        key: jax.Array | None = None,
        shared_features: bool = False,
        delta_targets: bool = False,
        options: FitOptions = FitOptions(),
        init: LGMFF | None = None,
    ) -> LGMFF:
        """Fit hyperparameters by maximum evidence, then the posterior.

        Args:
            X: inputs [state, control], shape (N, D + U), user units.
            Y: next states, shape (N, D) (also with ``delta_targets``: the model
                subtracts the state itself and predicts x' - x).
            num_frequencies: n, so M = 2n + 1 features.
            key: PRNG key for the base draws and restarts (default ``key(0)``); an int n
                means ``jax.random.key(n)``.
            shared_features: one feature set for all outputs (cheaper moment matching)
                instead of the thesis' per-output Φ_i.
            delta_targets: learn x' - x instead of x'; propagated exactly.
            options: hyperparameter search settings.
            init: a previous model of the same sizes whose hyperparameters seed the search
                (warm start between MBRL trials); None searches from scratch.
        """
        X, Y = validate_data(X, Y, num_frequencies)
        key = as_key(key)
        warm = None
        if init is not None:
            g = 1 if shared_features else Y.shape[1]
            if (init.shared, init.lengthscales.shape) != (shared_features, (g, X.shape[1])):
                raise ShapeError(
                    f"init model has lengthscales {init.lengthscales.shape} "
                    f"(shared={init.shared}); this fit needs {(g, X.shape[1])} "
                    f"(shared={shared_features})"
                )
            warm = {k: np.asarray(getattr(init, k)) for k in ("lengthscales", "noise", "signal")}
        k_omega, k_fit = jax.random.split(key)
        prep = _prepare(X, Y, num_frequencies, k_omega, shared_features, delta_targets)
        with jax.enable_x64(True):
            hyp = fit_hyperparameters(
                prep["xn"], prep["yn"], prep["omega"], shared_features, k_fit, options, init=warm
            )
        return cls._from_hyperparameters(
            lengthscales=hyp["lengthscales"],
            noise=hyp["noise"],
            signal=hyp["signal"],
            **prep,
            state_dim=Y.shape[1],
            shared=shared_features,
            delta=delta_targets,
        )

    @classmethod
    def with_hyperparameters(
        cls,
        X,
        Y,
        *,
        lengthscales,
        noise,
        signal,
        num_frequencies: int = 32,
        key: jax.Array | None = None,
        shared_features: bool = False,
        delta_targets: bool = False,
    ) -> LGMFF:
        """The posterior on (X, Y) at given hyperparameters (no evidence maximisation).

        Hyperparameters are in normalised units (inputs and targets standardised):
        lengthscales (Din,) or (G, Din), noise σ_n (D,) or scalar, signal s_f (D,) or
        scalar. The same ``key`` as :meth:`fit` gives the same base draws Ω.
        """
        X, Y = validate_data(X, Y, num_frequencies)
        k_omega, _ = jax.random.split(as_key(key))
        prep = _prepare(X, Y, num_frequencies, k_omega, shared_features, delta_targets)
        g, d = prep["omega"].shape[0], Y.shape[1]
        ls = np.broadcast_to(np.asarray(lengthscales, np.float64), (g, X.shape[1])).copy()
        return cls._from_hyperparameters(
            lengthscales=ls,
            noise=np.broadcast_to(np.asarray(noise, np.float64), (d,)).copy(),
            signal=np.broadcast_to(np.asarray(signal, np.float64), (d,)).copy(),
            **prep,
            state_dim=d,
            shared=shared_features,
            delta=delta_targets,
        )

    @classmethod
    def _from_hyperparameters(
        cls,
        *,
        omega,
        lengthscales,
        noise,
        signal,
        x_mean,
        x_std,
        y_mean,
        y_std,
        xn,
        yn,
        state_dim,
        shared,
        delta,
    ) -> LGMFF:
        gram, phi_y = _statistics(xn, yn, omega, lengthscales, shared)
        model = cls(
            omega=omega,
            lengthscales=lengthscales,
            noise=noise,
            signal=signal,
            x_mean=x_mean,
            x_std=x_std,
            y_mean=y_mean,
            y_std=y_std,
            gram=gram,
            phi_y=phi_y,
            yty=np.sum(yn * yn, axis=0),
            count=np.float64(len(xn)),
            predictive=None,
            state_dim=state_dim,
            control_dim=omega.shape[2] - state_dim,
            shared=shared,
            delta=delta,
        )
        return model._with_posterior()

    def _with_posterior(self) -> LGMFF:
        """Recompute the posterior (A_i⁻¹, w_i) from the sufficient statistics, float64."""
        check_parameters(self)
        d, m = self.phi_y.shape
        noise_var = np.asarray(self.noise, np.float64) ** 2
        jitter = noise_var / np.asarray(self.signal, np.float64) ** 2  # σ²λ
        weight_cov = np.empty((d, m, m))
        root = np.empty((d, m, m))
        weights = np.empty((d, m))
        for i in range(d):
            g = 0 if self.shared else i
            S = np.asarray(self.gram[g], np.float64) + jitter[i] * np.eye(m)
            evals, evecs = np.linalg.eigh(S)
            evals = np.maximum(evals, jitter[i])  # S ⪰ σ²λI exactly; rounding can undercut it
            # A⁻¹ = RᵀR with orthogonal rows R_j = σ e_j^{-1/2} v_jᵀ, each of norm ≤ s_f
            root[i] = np.sqrt(noise_var[i]) * evecs.T / np.sqrt(evals)[:, None]
            S_inv = (evecs / evals[None, :]) @ evecs.T
            weight_cov[i] = noise_var[i] * S_inv  # A⁻¹ = σ² S⁻¹
            weights[i] = S_inv @ np.asarray(self.phi_y[i], np.float64)  # w = S⁻¹Φy
        y_std = np.asarray(self.y_std, np.float64)
        w_user = weights * y_std[:, None]
        cov_user = weight_cov * (y_std**2)[:, None, None]
        root_user = root * y_std[:, None, None]
        second = (cov_user + w_user[:, :, None] * w_user[:, None, :])[:, 1:, 1:]
        n = self.omega.shape[1]
        s_cc, s_cs, s_ss = second[:, :n, :n], second[:, :n, n:], second[:, n:, n:]
        W, b = affine_frequencies(
            np.asarray(self.omega, np.float64),
            np.asarray(self.lengthscales, np.float64),
            np.asarray(self.x_mean, np.float64),
            np.asarray(self.x_std, np.float64),
        )
        pred = moments.Predictive(
            W=np.asarray(W),
            b=np.asarray(b),
            weights=w_user,
            weight_cov=cov_user,
            weight_root=root_user,
            s_blocks=np.stack([0.5 * (s_cc + s_ss), 0.5 * (s_cc - s_ss), 2.0 * s_cs], axis=1),
            out_mean=np.asarray(self.y_mean, np.float64),
            noise_var=noise_var * y_std**2,
            shared=self.shared,
            delta=self.delta,
        )
        for name in ("weights", "weight_cov", "weight_root", "s_blocks", "W", "b"):
            if not np.all(np.isfinite(getattr(pred, name))):
                raise NonFiniteError(f"the posterior's {name} is non-finite: the statistics are degenerate")
        return dataclasses.replace(self, predictive=pred)

    # ------------------------------------------------------------------ data updates
    def update(self, X, Y) -> LGMFF:
        """Add samples through the sufficient statistics (hyperparameters unchanged).

        Args:
            X: new inputs, shape (N', D + U). Y: new next states, shape (N', D).

        Returns:
            A new model equal to a posterior refit on all samples seen so far.
        """
        X, Y = validate_data(X, Y, None, expect=(self.input_dim, self.state_dim))
        check_parameters(self)
        xn, yn = self._normalise(X, Y)
        gram, phi_y = _statistics(xn, yn, np.asarray(self.omega), np.asarray(self.lengthscales), self.shared)
        gram = np.asarray(self.gram, np.float64) + gram
        phi_y = np.asarray(self.phi_y, np.float64) + phi_y
        new = dataclasses.replace(
            self,
            gram=gram,
            phi_y=phi_y,
            yty=np.asarray(self.yty) + np.sum(yn * yn, axis=0),
            count=np.float64(self.count) + len(X),
        )
        return new._with_posterior()

    def refit_posterior(self, X, Y) -> LGMFF:
        """Posterior on exactly (X, Y), keeping hyperparameters and normalisation."""
        X, Y = validate_data(X, Y, None, expect=(self.input_dim, self.state_dim))
        check_parameters(self)
        xn, yn = self._normalise(X, Y)
        fields = ("omega", "lengthscales", "noise", "signal", "x_mean", "x_std", "y_mean", "y_std")
        return LGMFF._from_hyperparameters(
            **{k: np.asarray(getattr(self, k)) for k in fields},
            xn=xn,
            yn=yn,
            state_dim=self.state_dim,
            shared=self.shared,
            delta=self.delta,
        )

    def _normalise(self, X: np.ndarray, Y: np.ndarray):
        T = Y - X[:, : self.state_dim] if self.delta else Y
        return (
            (X - np.asarray(self.x_mean)) / np.asarray(self.x_std),
            (T - np.asarray(self.y_mean)) / np.asarray(self.y_std),
        )

    # ------------------------------------------------------------------ prediction
    def predict(self, x, include_noise: bool = False):
        """Predictive mean and variance at deterministic inputs, Eq. (2.6)-(2.7).

        Args:
            x: inputs [state, control], shape (D + U,) or (B, D + U), user units.
            include_noise: add σ²_n to the variance (predict y rather than f).

        Returns:
            (mean, var), each (D,) or (B, D), user units.
        """
        x = jnp.asarray(x)
        if x.ndim not in (1, 2) or x.shape[-1] != self.input_dim:
            raise ShapeError(f"x must have shape ({self.input_dim},) or (B, {self.input_dim}), got {x.shape}")
        if not isinstance(x, jax.core.Tracer):  # inside jit the caller's own checks apply
            check_finite("x", x)
        mean, var = _predict(self.predictive, x[None] if x.ndim == 1 else x, include_noise)
        return (mean[0], var[0]) if x.ndim == 1 else (mean, var)

    def propagate(self, mean, var, u, include_noise: bool = False):
        """Exact moment matching, one step: N(mean, diag var) × u -> N(mean', diag var').

        Args:
            mean: (D,). var: (D,), ≥ 0 (zero is a deterministic state). u: (U,).

        Returns:
            (mean', var'), each (D,). Pure and jit/vmap/grad-able; see
            :mod:`trmbrl.models.moments`.
        """
        check_belief(mean, var, u, self.state_dim, self.control_dim)
        return _propagate(self.predictive, mean, var, u, include_noise)

    # ------------------------------------------------------------------ sizes, I/O
    @property
    def input_dim(self) -> int:
        return self.state_dim + self.control_dim

    @property
    def num_features(self) -> int:
        return 2 * int(self.omega.shape[1]) + 1

    def save(self, path) -> None:
        """Write the model to an npz file (no pickle); loads back bit for bit."""
        persistence.save_model(self, path)

    @classmethod
    def load(cls, path) -> LGMFF:
        """Read a model written by :meth:`save`, validating every field."""
        return persistence.load_model(cls, path)


_propagate = jax.jit(moments.propagate, static_argnames=("include_noise",))


@partial(jax.jit, static_argnames=("include_noise",))
def _predict(p: moments.Predictive, xb: jax.Array, include_noise: bool):
    """Eq. (2.6)-(2.7) for a batch xb (B, Din) -> mean, var (B, D)."""
    d = p.weights.shape[0]
    phis = jax.vmap(lambda W, b: feature_map(xb, W, b))(p.W, p.b)  # (G, B, M)
    phis = jnp.broadcast_to(phis, (d,) + phis.shape[1:])
    mean = p.out_mean[None, :] + jnp.einsum("ibm,im->bi", phis, p.weights)
    # Σ_j (R_j φ)², R the orthogonal-row root of A⁻¹: forming φᵀA⁻¹φ from A⁻¹ itself
    # cancels large terms and loses results below ~1e-4·‖A⁻¹‖ in float32
    var = jnp.sum(jnp.square(jnp.einsum("ijm,ibm->bij", p.weight_root, phis)), axis=-1)
    if include_noise:
        var = var + p.noise_var[None, :]
    if p.delta:
        mean = mean + xb[:, :d]
    return mean, jnp.maximum(var, 0.0)


def _statistics(xn, yn, omega, lengthscales, shared: bool):
    """(ΣΦΦᵀ (G, M, M), ΣΦy (D, M)) in float64, over rows padded to a capacity (no compile
    per sample count)."""
    with jax.enable_x64(True):
        gram, phi_y = _statistics_padded(
            *padded(np.asarray(xn, np.float64), np.asarray(yn, np.float64)),
            jnp.asarray(omega),
            jnp.asarray(lengthscales),
            shared,
        )
        return np.asarray(gram), np.asarray(phi_y)


@partial(jax.jit, static_argnames=("shared",))
def _statistics_padded(xn, yn, mask, omega, lengthscales, shared):
    def one(args):
        phi = features_normalised(xn, *args) * mask[:, None]
        return phi.T @ phi, phi.T @ yn

    gram, b = jax.lax.map(one, (omega, lengthscales))  # one group at a time: N × M memory
    if shared:
        return gram, b[0].T
    g = jnp.arange(gram.shape[0])
    return gram, b[g, :, g]  # output i's own features and targets


def _prepare(X, Y, num_frequencies, key, shared, delta) -> dict:
    """Base draws and normalisation shared by :meth:`LGMFF.fit` and friends."""
    d = Y.shape[1]
    with jax.enable_x64(True):
        omega = np.asarray(draw_base_frequencies(key, 1 if shared else d, num_frequencies, X.shape[1]))
    T = Y - X[:, :d] if delta else Y
    x_mean, x_std = _moments_of(X)
    y_mean, y_std = _moments_of(T)
    return dict(
        omega=omega,
        x_mean=x_mean,
        x_std=x_std,
        y_mean=y_mean,
        y_std=y_std,
        xn=(X - x_mean) / x_std,
        yn=(T - y_mean) / y_std,
    )


def _moments_of(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    mean = A.mean(axis=0)
    std = A.std(axis=0)
    return mean, np.where(std > _STD_FLOOR * np.maximum(1.0, np.abs(mean)), std, 1.0)
