"""How well the sensors observe the tip wrench: the sensor noise propagated through an estimator.

An estimator's static map takes raw sensor readings — end-disc position p (3,) m, end-disc
orientation R (3, 3), gauge tensions F (3,) N — to a wrench ŵ (6,) [N, N·m]. With
independent Gaussian sensor noise (σ_p per axis; an orientation error R·exp([δω]×) with
δω ~ N(0, σ_o² I₃) rad in the disc frame; σ_F per gauge) its first-order covariance is

    Σ_ŵ = A Σ_s Aᵀ,   A = ∂ŵ/∂s (6, 9) by central differences,   s = (δp, δω, δF),
    Σ_s = diag(σ_p² I₃, σ_o² I₃, σ_F² I₃).

The eigenvector of the force block with the largest variance names the poorly observed
direction (for the paper's set-up: the backbone's axial direction, through the stiff axial
row E·A/L0 of K). numpy only.

An observer with memory (EFOGM's filtered q̇ and residual, the ``simulated`` Lc, SAFE's
filter) is linearised the same way over time (:func:`propagated_covariance`): around a
stationary, noise-free log, a reading perturbed at sample m alone gives the impulse response
H_j = ∂ŵ_{m+j}/∂s_m (6, 9), j = 0 … L−1, and white sensor noise gives the stationary

    Σ_ŵ = Σ_j H_j Σ_s H_jᵀ

(for a static map only H_0 ≠ 0, and this is ``A Σ_s Aᵀ`` above). The ``constant`` Lc mode
reads its Lc from the first sample: that is a per-run offset, not a spread, and m > 0 leaves
it out.
"""

from __future__ import annotations

import copy
import copyreg
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from models import validation

from .lc_simulated import shared_batches
from .measurement import MeasurementLog

__all__ = ["ObservabilityReport", "predicted_wrench_covariance", "observability", "stationary_log",
           "propagated_covariance", "propagated_covariances", "noisy_log", "direction_name", "SENSORS"]

SENSORS = ("mocap_position", "mocap_orientation", "gauges")  # the three noise blocks of s

_STEPS = (1e-7, 1e-7, 1e-5)  # central-difference steps: m, rad, N


def _rotvec_matrix(w: np.ndarray) -> np.ndarray:
    """exp([w]×) (3, 3) by Rodrigues, w (3,) rad."""
    a = float(np.linalg.norm(w))
    k = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if a < 1e-12:
        return np.eye(3) + k + 0.5 * k @ k
    return np.eye(3) + np.sin(a) / a * k + (1.0 - np.cos(a)) / a**2 * (k @ k)


def _rotvec_matrices(w: np.ndarray) -> np.ndarray:
    """exp([w_k]×) (n, 3, 3) for w (n, 3) rad: :func:`_rotvec_matrix` of every row, the same
    numbers (|w| as its dot product, a² as pow, the same sums in the same order)."""
    a = np.sqrt(np.matmul(w[:, None, :], w[:, :, None])[:, 0, 0])
    k = np.zeros((len(w), 3, 3))
    k[:, 0, 1], k[:, 0, 2], k[:, 1, 2] = -w[:, 2], w[:, 1], -w[:, 0]
    k[:, 1, 0], k[:, 2, 0], k[:, 2, 1] = w[:, 2], -w[:, 1], w[:, 0]
    small = a < 1e-12
    safe = np.where(small, 1.0, a)
    s = np.where(small, 1.0, np.sin(safe) / safe)                          # 1 below 1e-12: I + k + k²/2
    c = np.where(small, 0.5, (1.0 - np.cos(safe)) / np.float_power(safe, 2))
    return np.eye(3) + s[:, None, None] * k + c[:, None, None] * (k @ k)


def sensitivity(wrench_fn: Callable, position, rotation, tensions) -> np.ndarray:
    """A = ∂ŵ/∂(δp, δω, δF), (6, 9), by central differences around the readings."""
    p = validation.array("position", position, (3,))
    r = validation.array("rotation", rotation, (3, 3))
    f = validation.array("tensions", tensions, (3,))
    cols = []
    for block in range(3):
        h = _STEPS[block]
        for i in range(3):
            e = np.zeros(3)
            e[i] = h
            out = []
            for s in (1.0, -1.0):
                args = [p, r, f]
                if block == 0:
                    args[0] = p + s * e
                elif block == 1:
                    args[1] = r @ _rotvec_matrix(s * e)
                else:
                    args[2] = f + s * e
                out.append(np.asarray(wrench_fn(*args), dtype=float).reshape(6))
            cols.append((out[0] - out[1]) / (2 * h))
    return np.column_stack(cols)


def predicted_wrench_covariance(wrench_fn: Callable, position, rotation, tensions, *,
                                position_noise: float, orientation_noise: float,
                                tension_noise: float) -> np.ndarray:
    """Σ_ŵ (6, 6) of ``wrench_fn(p (3,), R (3, 3), F (3,)) -> (6,)`` at these readings.

    Noise σs: ``position_noise`` m per axis, ``orientation_noise`` rad per axis (disc
    frame), ``tension_noise`` N per gauge.
    """
    sig = [validation.number(n, v, 0.0, 1e3) for n, v in (
        ("position_noise", position_noise), ("orientation_noise", orientation_noise),
        ("tension_noise", tension_noise))]
    a = sensitivity(wrench_fn, position, rotation, tensions)
    var = np.repeat(np.square(sig), 3)
    return (a * var) @ a.T


@dataclass(frozen=True)
class ObservabilityReport:
    """Predicted spread of a wrench estimate.

    Attributes:
        covariance: (6, 6) [N², N²·m, N²·m²].
        force_sigma: (3,) N, σ of Fx, Fy, Fz.
        weakest_direction: (3,) unit vector (base frame) of the largest force variance.
        weakest_sigma: N, σ along it. strongest_sigma: N, σ along the best observed direction.
    """

    covariance: np.ndarray
    force_sigma: np.ndarray
    weakest_direction: np.ndarray
    weakest_sigma: float
    strongest_sigma: float

    def to_dict(self) -> dict:
        return {"force_sigma_N": self.force_sigma.tolist(), "weakest_direction": self.weakest_direction.tolist(),
                "weakest_sigma_N": self.weakest_sigma, "strongest_sigma_N": self.strongest_sigma}


def observability(covariance) -> ObservabilityReport:
    """The force block's σs and principal directions of a wrench covariance (6, 6)."""
    cov = validation.array("covariance", covariance, (6, 6))
    val, vec = np.linalg.eigh(0.5 * (cov[:3, :3] + cov[:3, :3].T))
    val = np.maximum(val, 0.0)
    d = vec[:, -1] * (1.0 if vec[np.argmax(np.abs(vec[:, -1])), -1] >= 0 else -1.0)
    return ObservabilityReport(cov, np.sqrt(np.maximum(np.diag(cov)[:3], 0.0)), d,
                               float(np.sqrt(val[-1])), float(np.sqrt(val[0])))


def stationary_log(position, rotation, tensions, *, rate: float, duration: float, wrench=None,
                   q=None) -> MeasurementLog:
    """A noise-free log holding one set of readings: p (3,) m, R (3, 3), F (3,) N, at ``rate`` Hz
    for ``duration`` s; ``wrench`` (6,) N, N·m and ``q`` (3,) the truth the ``simulated`` and
    ``oracle`` Lc modes read (optional)."""
    rate = validation.number("rate", rate, 1e-3, 1e5)
    n = int(round(validation.number("duration", duration, 1e-6, 3600.0) * rate)) + 1
    rep = (lambda v, shape: None if v is None else np.broadcast_to(validation.array("truth", v, shape), (n, *shape)))
    return MeasurementLog(time=np.arange(n) / rate, tip_position=rep(position, (3,)), tip_rotation=rep(rotation, (3, 3)),
                          tensions=rep(tensions, (3,)), true_wrench=rep(wrench, (6,)), true_q=rep(q, (3,)))


def noisy_log(log: MeasurementLog, *, position_noise: float, orientation_noise: float, tension_noise: float,
              seed: int) -> MeasurementLog:
    """``log`` with white sensor noise drawn from ``seed``: p + δp, R·exp([δω]×) (disc frame), F + δF;
    σs as :func:`predicted_wrench_covariance`. Truth (wrench, q) kept."""
    sig = [validation.number(n, v, 0.0, 1e3) for n, v in (
        ("position_noise", position_noise), ("orientation_noise", orientation_noise),
        ("tension_noise", tension_noise))]
    rng = np.random.default_rng(validation.integer("seed", seed, 0))
    n = len(log)
    p = log.tip_position + rng.normal(0.0, sig[0], (n, 3))
    r = log.tip_rotation @ _rotvec_matrices(rng.normal(0.0, sig[1], (n, 3)))
    f = log.tensions + rng.normal(0.0, sig[2], (n, 3))
    return MeasurementLog(time=log.time, tip_position=p, tip_rotation=r, tensions=f, true_wrench=log.true_wrench,
                          true_q=log.true_q)


def _perturbed(log: MeasurementLog, m: int, block: int, i: int, h: float) -> MeasurementLog:
    p, r, f = log.tip_position.copy(), log.tip_rotation.copy(), log.tensions.copy()
    e = np.zeros(3)
    e[i] = h
    if block == 0:
        p[m] += e
    elif block == 1:
        r[m] = r[m] @ _rotvec_matrix(e)
    else:
        f[m] += e
    return MeasurementLog(time=log.time, tip_position=p, tip_rotation=r, tensions=f, true_wrench=log.true_wrench,
                          true_q=log.true_q)


def _perturbed_rest(log: MeasurementLog, m: int, block: int, i: int, h: float) -> MeasurementLog:
    """``_perturbed(log, m, block, i, h).segment(m, len(log))``, only those rows built: the same
    numbers (the log's pose-derived q is computed row by row)."""
    rest = log.segment(m, len(log))
    p, r, f = rest.tip_position.copy(), rest.tip_rotation.copy(), rest.tensions.copy()
    e = np.zeros(3)
    e[i] = h
    if block == 0:
        p[0] += e
    elif block == 1:
        r[0] = r[0] @ _rotvec_matrix(e)
    else:
        f[0] += e
    return MeasurementLog(time=rest.time, tip_position=p, tip_rotation=r, tensions=f, true_wrench=rest.true_wrench,
                          true_q=rest.true_q)


def propagated_covariance(observer, log: MeasurementLog, start: int, *, position_noise: float,
                          orientation_noise: float, tension_noise: float) -> dict[str, np.ndarray]:
    """Stationary Σ_ŵ (6, 6) of ``observer`` (``batch(log) -> .wrench (N, 6)``) under white sensor noise.

    The impulse responses to a reading perturbed at sample ``start`` are taken to the end of
    ``log`` (a noise-free log, e.g. :func:`stationary_log`, long enough after ``start`` for the
    observer to forget the perturbation). Noise σs as :func:`predicted_wrench_covariance`.

    Returns:
        {"total": Σ (6, 6), and per sensor block of :data:`SENSORS`: its share (6, 6)}.
    """
    return propagated_covariances({0: observer}, log, start, position_noise=position_noise,
                                  orientation_noise=orientation_noise, tension_noise=tension_noise)[0]


def propagated_covariances(observers: dict, log: MeasurementLog, start: int, *, position_noise: float,
                           orientation_noise: float, tension_noise: float) -> dict:
    """:func:`propagated_covariance` of every observer in ``observers`` {key: observer}: {key: result}.

    The same numbers as one full batch per perturbed log and observer, for less work: samples
    before ``start`` are the same in every perturbed log, so each observer runs over them once
    and every perturbed log continues from a copy of that state (``batch(segment, reset=False)``
    gives the numbers of one batch); each perturbed log is built once for all observers, and the
    ``simulated`` Lc of observers sharing a model is integrated once per perturbed log
    (:func:`estimators.lc_simulated.shared_batches`). Each observer needs ``batch(log, reset=...)``
    with that segment property; it is reset and left after the samples before ``start``.
    """
    sig = [validation.number(n, v, 0.0, 1e3) for n, v in (
        ("position_noise", position_noise), ("orientation_noise", orientation_noise),
        ("tension_noise", tension_noise))]
    start = validation.integer("start", start, 1, len(log) - 1)
    out: dict = {key: {} for key in observers}
    with shared_batches():
        prefix = log.segment(0, start)
        for obs in observers.values():
            obs.batch(prefix, reset=True)
        for block, name in enumerate(SENSORS):
            h = _STEPS[block]
            cov = {key: np.zeros((6, 6)) for key in observers}
            for i in range(3):
                w: dict = {key: [] for key in observers}
                for s in (1.0, -1.0):
                    rest = _perturbed_rest(log, start, block, i, s * h)
                    for key, obs in observers.items():
                        w[key].append(_copy(obs).batch(rest, reset=False).wrench)
                for key in observers:
                    resp = (w[key][0] - w[key][1]) / (2 * h)          # H_j e_i, (L, 6)
                    cov[key] += sig[block] ** 2 * resp.T @ resp        # Σ_j H_j e_i σ² e_iᵀ H_jᵀ
            for key in observers:
                out[key][name] = cov[key]
    for key in observers:
        out[key]["total"] = sum(out[key][n] for n in SENSORS)
    return out


def _copy(observer):
    """A deep copy of ``observer`` (its state after the samples it has seen) sharing its model:
    ``copy.deepcopy(observer, {id(model): model})``, built by :func:`_deep_copy`."""
    model = getattr(observer, "model", None)
    return _deep_copy(observer, {} if model is None else {id(model): model})


_ATOMIC = frozenset({int, float, bool, str, bytes, complex, type(None)})
_COPY_HOOKS = ("__deepcopy__", "__reduce_ex__", "__reduce__", "__getstate__", "__setstate__", "__getnewargs__",
               "__getnewargs_ex__")
_PLAIN: dict[type, bool] = {}   # class -> copy.deepcopy rebuilds its instances as cls.__new__(cls) + their __dict__
_MISSING = object()


def _plain(cls: type) -> bool:
    """True if ``copy.deepcopy`` copies instances of ``cls`` through ``object.__reduce_ex__``: a
    new instance and a deep copy of the __dict__ (no slots, no builtin base, no copy or pickle hooks)."""
    if cls not in _PLAIN:
        _PLAIN[cls] = (cls not in copyreg.dispatch_table
                       and all(b is object or (b.__module__ != "builtins" and "__slots__" not in vars(b))
                               for b in cls.__mro__)
                       and all(getattr(cls, h, None) is getattr(object, h, None) for h in _COPY_HOOKS))
    return _PLAIN[cls]


def _deep_copy(obj, memo: dict):
    """``copy.deepcopy(obj, memo)``, the same graph (what is shared stays shared, every numeric
    array copied in its own memory order) with less Python per object for what an observer
    holds: plain instances, dicts, lists, tuples, numeric arrays, atoms; anything else is
    left to ``copy.deepcopy`` with the same memo."""
    cls = type(obj)
    if cls in _ATOMIC:
        return obj
    key = id(obj)
    done = memo.get(key, _MISSING)
    if done is not _MISSING:
        return done
    if cls is np.ndarray and not obj.dtype.hasobject:
        y = memo[key] = obj.copy(order="K")          # ndarray.__deepcopy__ of a numeric array
    elif cls is dict:
        y = memo[key] = {}
        for k, v in obj.items():
            y[k if type(k) in _ATOMIC else _deep_copy(k, memo)] = v if type(v) in _ATOMIC else _deep_copy(v, memo)
    elif cls is list:
        y = memo[key] = []
        y.extend(_deep_copy(v, memo) for v in obj)
    elif cls is tuple:
        items = [_deep_copy(v, memo) for v in obj]
        done = memo.get(key, _MISSING)               # reached again through its own items
        if done is not _MISSING:
            return done
        y = memo[key] = obj if all(a is b for a, b in zip(items, obj)) else tuple(items)
    elif _plain(cls):
        y = memo[key] = cls.__new__(cls)
        if obj.__dict__:
            y.__dict__.update(_deep_copy(obj.__dict__, memo))
    else:
        y = copy.deepcopy(obj, memo)
    return y


def direction_name(direction, disc_axis) -> str:
    """A force direction (3,) in words: its dominant base-frame axis, and whether it runs along
    the end disc's axis ``disc_axis`` (3,) (|cos| > 0.9: the axial row, Lc) or across it (the
    bending rows, β, γ)."""
    d = validation.array("direction", direction, (3,))
    n = validation.array("disc_axis", disc_axis, (3,))
    d, n = d / np.linalg.norm(d), n / np.linalg.norm(n)
    axis = "F" + "xyz"[int(np.argmax(np.abs(d)))]
    c = abs(float(d @ n))
    through = "the axial row (along the disc axis" if c > 0.9 else "the bending rows (across the disc axis"
    return f"{axis} through {through}, |cos| = {c:.2f})"
