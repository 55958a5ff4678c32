"""The lab's sensors: motion capture of the end disc and tension gauges, with seeded noise.

The twin's lab gives only what the sensors give — time, the end-disc pose and the gauge
tensions (:class:`LabSample`) — plus the simulation truth beside it (:class:`TwinTruth`).
Turning the pose into configuration variables is the estimators' job, not the lab's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from models.validation import array, number

__all__ = ["small_rotation", "rotation_of", "rotations_of", "bend_from_rotation", "bends_from_rotations", "TwinTruth",
           "LabSample", "LabRecord", "Lab"]


def small_rotation(rng: np.random.Generator, sigma: float) -> np.ndarray:
    """exp([ω]×), ω ~ N(0, σ² I₃) rad (Rodrigues): a random rotation (3, 3) of size ~σ.

    Written out rather than ``Rotation.from_rotvec``: scipy's quaternion route differs in
    the last bit, and the lab's noise stream is part of the reproducible record.
    """
    return rotation_of(rng.normal(0.0, sigma, 3))


def rotation_of(w: np.ndarray) -> np.ndarray:
    """exp([w]×) (3, 3) of a rotation vector w (3,) rad, Rodrigues:
    I + sin(a)/a·K + (1 − cos a)/a²·K², K = [w]×, a = |w| (I + K below a = 1e-12)."""
    a = math.sqrt(w.dot(w))                  # |w| as np.linalg.norm computes it
    x, y, z = w.tolist()
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    if a < 1e-12:
        return _EYE + k
    return _EYE + np.sin(a) / a * k + (1.0 - np.cos(a)) / a**2 * (k @ k)


_EYE = np.eye(3)
_EYE.flags.writeable = False


def rotations_of(w: np.ndarray) -> np.ndarray:
    """:func:`rotation_of` of each row of w (n, 3) rad: (n, 3, 3), the same numbers row by row (|w|² by
    the same BLAS dot, a² by Python's power, numpy's elementwise sin, cos and stacked matrix products)."""
    w = np.ascontiguousarray(w, dtype=float)
    a = np.sqrt(np.array([r.dot(r) for r in w]))
    k = np.zeros((len(w), 3, 3))
    x, y, z = w[:, 0], w[:, 1], w[:, 2]
    k[:, 0, 1], k[:, 0, 2], k[:, 1, 0], k[:, 1, 2], k[:, 2, 0], k[:, 2, 1] = -z, y, z, -x, -y, x
    small = a < 1e-12
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (np.sin(a) / a)[:, None, None]
        c = ((1.0 - np.cos(a)) / np.array([v**2 for v in a.tolist()]))[:, None, None]
        out = _EYE + s * k + c * np.matmul(k, k)
    if small.any():
        out[small] = _EYE + k[small]
    return out


def bend_from_rotation(rotation: np.ndarray) -> tuple[float, float]:
    """(β, γ) rad of an end disc whose axis is z = R[:, 2] = [sβcγ, sβsγ, cβ]; γ = 0 at β = 0.

    The twin's truth. The estimators derive their own β, γ from the measured pose
    (``estimators.kinematics``); the two sides share no code (docs/architecture.md).
    """
    z = rotation[:, 2]
    return float(np.arctan2(np.hypot(z[0], z[1]), z[2])), float(np.arctan2(z[1], z[0]))


def bends_from_rotations(rotations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`bend_from_rotation` of each of rotations (n, 3, 3): (β (n,), γ (n,)) rad, the same numbers."""
    z = rotations[:, :, 2]
    return np.arctan2(np.hypot(z[:, 0], z[:, 1]), z[:, 2]), np.arctan2(z[:, 1], z[:, 0])


@dataclass(frozen=True)
class TwinTruth:
    """Ground truth of the twin at one instant.

    Attributes:
        q: (3,) [β rad, γ rad, Lc m], β, γ from the end disc, Lc = L0 + Σ axial.
        wrench: (6,) external wrench on the end-disc centre [F N, M N·m], base frame.
        tensions: (3,) N, true cable tensions at the base.
        tip_position: (3,) m, end-disc centre, base frame.
        tip_rotation: (3, 3), columns = end-disc axes in the base frame.
    """

    q: np.ndarray
    wrench: np.ndarray
    tensions: np.ndarray
    tip_position: np.ndarray
    tip_rotation: np.ndarray

    def __post_init__(self) -> None:
        # one finiteness check over all fields (once per lab sample); the named error on failure
        try:
            arrs = [np.array(getattr(self, name), dtype=float) for name, _ in _TRUTH_SHAPES]
            ok = (all(a.shape == shape for a, (_, shape) in zip(arrs, _TRUTH_SHAPES))
                  and bool(np.isfinite(np.concatenate([a.ravel() for a in arrs])).all()))
        except (TypeError, ValueError):
            ok = False
        if not ok:
            arrs = [array(f"truth.{name}", getattr(self, name), shape) for name, shape in _TRUTH_SHAPES]
        for (name, _), a in zip(_TRUTH_SHAPES, arrs):
            object.__setattr__(self, name, a)

    @classmethod
    def trusted(cls, q: np.ndarray, wrench: np.ndarray, tensions: np.ndarray, tip_position: np.ndarray,
                tip_rotation: np.ndarray) -> "TwinTruth":
        """The truth from arrays the twin built itself: float64 arrays of the field shapes, checked
        finite by the caller; taken as they are (no copy, no per-field check)."""
        truth = object.__new__(cls)
        truth.__dict__.update(q=q, wrench=wrench, tensions=tensions, tip_position=tip_position,
                              tip_rotation=tip_rotation)
        return truth


_TRUTH_SHAPES = (("q", (3,)), ("wrench", (6,)), ("tensions", (3,)), ("tip_position", (3,)), ("tip_rotation", (3, 3)))


@dataclass(frozen=True)
class LabSample:
    """One reading of every lab sensor, with the twin's truth at that instant.

    Attributes:
        time: s.
        tip_position: (3,) m, mocap end-disc centre, base frame.
        tip_rotation: (3, 3), mocap end-disc orientation (columns = disc axes), base frame.
        tensions: (3,) N, tension-gauge readings of cables 1..3.
        truth: :class:`TwinTruth`.
    """

    time: float
    tip_position: np.ndarray
    tip_rotation: np.ndarray
    tensions: np.ndarray
    truth: TwinTruth


class LabRecord:
    """The lab samples of one run in fixed-size numpy buffers (struct of arrays), allocated
    once for the run's known sample count: ~40 float64 per sample, no Python object kept per
    sample, so memory does not grow with per-sample overhead.

    A sequence of :class:`LabSample` (``len``, ``record[i]``, iteration, in time order).

    Attributes (N = len(record), views of the filled part):
        time: (N,) s.  tip_position: (N, 3) m.  tip_rotation: (N, 3, 3).  tensions: (N, 3) N.
        true_q: (N, 3) [rad, rad, m].  true_wrench: (N, 6) [N, N·m].  true_tensions: (N, 3) N.
        true_tip_position: (N, 3) m.  true_tip_rotation: (N, 3, 3).
    """

    _pending = None   # (class default) a filler of rows held but not yet derived, run before any read

    _SHAPES = {"time": (), "tip_position": (3,), "tip_rotation": (3, 3), "tensions": (3,),
               "true_q": (3,), "true_wrench": (6,), "true_tensions": (3,), "true_tip_position": (3,),
               "true_tip_rotation": (3, 3)}

    def __init__(self, capacity: int) -> None:
        if isinstance(capacity, bool) or not isinstance(capacity, (int, np.integer)) or capacity < 0:
            raise ValueError(f"capacity = {capacity!r} is out of range: allowed an integer >= 0")
        self._buf = {k: np.empty((int(capacity), *shape)) for k, shape in self._SHAPES.items()}
        self._rows = tuple(self._buf.values())   # in the order of _SHAPES
        self._n = 0
        self._pending = None

    @property
    def capacity(self) -> int:
        return self._buf["time"].shape[0]

    def append(self, sample: LabSample) -> None:
        """Copy one sample into the next row (ValueError when full)."""
        if self._pending is not None:
            self._complete()
        i = self._n
        if i >= self.capacity:
            raise ValueError(f"LabRecord is full ({self.capacity} samples)")
        time, p, r, t, q, w, tt, tp, tr = self._rows
        truth = sample.truth
        time[i], p[i], r[i], t[i] = sample.time, sample.tip_position, sample.tip_rotation, sample.tensions
        q[i], w[i], tt[i], tp[i], tr[i] = truth.q, truth.wrench, truth.tensions, truth.tip_position, truth.tip_rotation
        self._n = i + 1

    def _complete(self) -> None:
        """Run the pending filler (``twin.lab_run``: the rows a compiled block left to derive)."""
        fill, self._pending = self._pending, None
        fill()

    def __getstate__(self) -> dict:
        """The state for copy, deepcopy and pickle: the rows derived first, the filler (which writes
        into this record's buffers) not part of it."""
        if self._pending is not None:
            self._complete()
        return {k: v for k, v in self.__dict__.items() if k != "_pending"}

    def __getattr__(self, name: str) -> np.ndarray:
        buf = self.__dict__.get("_buf")
        if buf is None or name not in buf:
            raise AttributeError(name)
        if self._pending is not None:
            self._complete()
        return buf[name][:self._n]

    def __len__(self) -> int:
        return self._n

    def __getitem__(self, i: int) -> LabSample:
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(self._n))]
        k = int(i) + self._n if int(i) < 0 else int(i)
        if not 0 <= k < self._n:
            raise IndexError(f"sample {i} of {self._n}")
        if self._pending is not None:
            self._complete()
        b = self._buf
        truth = TwinTruth(q=b["true_q"][k], wrench=b["true_wrench"][k], tensions=b["true_tensions"][k],
                          tip_position=b["true_tip_position"][k], tip_rotation=b["true_tip_rotation"][k])
        return LabSample(time=float(b["time"][k]), tip_position=b["tip_position"][k].copy(),
                         tip_rotation=b["tip_rotation"][k].copy(), tensions=b["tensions"][k].copy(), truth=truth)

    def __iter__(self):
        return (self[k] for k in range(self._n))


class Lab:
    """Mocap (σ_p per axis, σ_o per axis of a body-frame rotation) and tension gauges (σ_F).

    A gauge reads ``gain · T(t − skew) + offset + noise`` (gain (3,), offset (3,) N): its
    clock lags the mocap's by ``time_skew`` s, so the reading stamped t is the tension at
    t − skew. T(t − skew) is the straight line through the true tensions of the previous
    and the current lab sample, T_k − (T_k − T_{k−1})·skew/(t_k − t_{k−1}): interpolation for
    0 ≤ skew ≤ Δt, extrapolation for a lead (skew < 0) or skew > Δt; exact for tensions
    linear in time, O(T̈·Δt·|skew|) otherwise. Without a previous sample within 1.5 sample
    periods (the first sample, or after a pause in sampling) the tension is taken as
    constant, T(t − skew) = T_k.

    All noise is drawn from ``rng``, in a fixed order per sample (position, orientation,
    tensions), so the same seed gives the same measurements.
    """

    def __init__(self, *, position_noise: float, orientation_noise: float, tension_noise: float,
                 gauge_offset=(0.0, 0.0, 0.0), gauge_gain=(1.0, 1.0, 1.0), time_skew: float = 0.0,
                 sample_period: float = 1.0) -> None:
        self._scales = np.zeros(9)  # σ of the 9 normals drawn per sample: position, orientation, tension
        self.position_noise = position_noise
        self.orientation_noise = orientation_noise
        self.tension_noise = tension_noise
        self.gauge_offset = array("gauge_offset", gauge_offset, (3,))
        self.gauge_gain = array("gauge_gain", gauge_gain, (3,))
        self.time_skew = float(time_skew)
        self.sample_period = float(sample_period)
        self.reset()

    def _noise(slot: int, name: str, unit: str):  # a σ >= 0 kept in self._scales[3 slot : 3 slot + 3]
        def get(self) -> float:
            return float(self._scales[3 * slot])

        def put(self, value) -> None:
            self._scales[3 * slot:3 * slot + 3] = number(name, value, 0.0)
        return property(get, put, doc=f"σ of the {name.split('_')[0]} noise, {unit} (>= 0)")

    position_noise = _noise(0, "position_noise", "m")
    orientation_noise = _noise(1, "orientation_noise", "rad")
    tension_noise = _noise(2, "tension_noise", "N")
    del _noise

    def reset(self) -> None:
        """Forget the previous sample (a new run)."""
        self._last: tuple[float, np.ndarray] | None = None

    def _skewed(self, time: float, tensions: np.ndarray) -> np.ndarray:
        """True tensions (3,) N at time − skew (class docstring)."""
        last, self._last = self._last, (time, tensions)
        if self.time_skew == 0.0 or last is None:
            return tensions
        dt = time - last[0]
        if not 0.0 < dt <= 1.5 * self.sample_period:
            return tensions
        return tensions - (tensions - last[1]) * (self.time_skew / dt)

    def noise_block(self, rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
        """The noise of the next n samples: (n, 9) σ-scaled normals (position m, orientation rad, tension N)
        and (n, 3, 3) the orientation noises exp([ω]×); the draws and numbers of n calls of :meth:`measure`."""
        noise = 0.0 + self._scales * rng.standard_normal((n, 9))
        return noise, rotations_of(noise[:, 3:6])

    def measure(self, rng: np.random.Generator, time: float, truth: TwinTruth) -> LabSample:
        """One sample of all sensors around ``truth`` at ``time`` s."""
        # one draw of 9 standard normals: the stream of rng.normal(0, σ, 3) for the position, the
        # orientation and the tensions in turn (numpy: normal = loc + scale·standard_normal)
        noise = 0.0 + self._scales * rng.standard_normal(9)
        p = truth.tip_position + noise[:3]
        r = truth.tip_rotation @ rotation_of(noise[3:6].copy())
        tension = self._skewed(float(time), truth.tensions)
        tensions = self.gauge_gain * tension + self.gauge_offset + noise[6:]
        return LabSample(time=float(time), tip_position=p, tip_rotation=r, tensions=tensions, truth=truth)
