"""What the lab (or the twin) measures at one instant, and the truth beside it.

numpy only: a log recorded on a real robot fills the same types (``truth=None``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Truth", "Measurement", "MeasurementLog"]

_TRUTH_FIELDS = ("true_q", "true_wrench", "true_tensions", "true_tip_position", "true_tip_rotation")


def _vec(name: str, value, shape: tuple[int, ...]) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or inf: {arr}")
    return arr


@dataclass(frozen=True)
class Truth:
    """Ground truth, known only in simulation.

    Attributes:
        q: (3,) [beta rad, gamma rad, Lc m].
        wrench: (6,) external wrench on the end-disc centre [F N, M N·m], base frame.
        tensions: (3,) N, true cable tensions.
        tip_position: (3,) m, base frame.
        tip_rotation: (3, 3) end-disc orientation, columns = disc axes in base frame.
    """

    q: np.ndarray
    wrench: np.ndarray
    tensions: np.ndarray
    tip_position: np.ndarray
    tip_rotation: np.ndarray

    def __post_init__(self) -> None:
        for name, shape in (("q", (3,)), ("wrench", (6,)), ("tensions", (3,)),
                            ("tip_position", (3,)), ("tip_rotation", (3, 3))):
            object.__setattr__(self, name, _vec(f"truth.{name}", getattr(self, name), shape))


@dataclass(frozen=True)
class Measurement:
    """One sample of the lab's sensors.

    Attributes:
        time: s.
        tip_position: (3,) m, mocap end-disc centre, base frame.
        tip_rotation: (3, 3) mocap end-disc orientation (columns = disc axes), base frame.
        tensions: (3,) N, tension-gauge readings of cables 1..3 (>= 0 expected).
        q_position: (3,) q = [beta, gamma, Lc] from the tip position only (as the paper).
        q_orientation: (3,) q from the end-disc orientation (Lc from the position).
        truth: simulation ground truth, or None for real-robot data.
    """

    time: float
    tip_position: np.ndarray
    tip_rotation: np.ndarray
    tensions: np.ndarray
    q_position: np.ndarray
    q_orientation: np.ndarray
    truth: Truth | None = None

    def __post_init__(self) -> None:
        t = float(self.time)
        if not np.isfinite(t):
            raise ValueError(f"time must be finite, got {self.time!r}")
        object.__setattr__(self, "time", t)
        for name, shape in (("tip_position", (3,)), ("tip_rotation", (3, 3)), ("tensions", (3,)),
                            ("q_position", (3,)), ("q_orientation", (3,))):
            object.__setattr__(self, name, _vec(name, getattr(self, name), shape))


@dataclass
class MeasurementLog:
    """A time series of measurements as stacked arrays (struct of arrays).

    Attributes (N samples):
        time: (N,) s, strictly increasing.
        tip_position: (N, 3) m;  tip_rotation: (N, 3, 3);  tensions: (N, 3) N;
        q_position, q_orientation: (N, 3).
        true_q: (N, 3), true_wrench: (N, 6), true_tensions: (N, 3), true_tip_position: (N, 3),
        true_tip_rotation: (N, 3, 3): all given (simulation) or all None (real robot).
    """

    time: np.ndarray
    tip_position: np.ndarray
    tip_rotation: np.ndarray
    tensions: np.ndarray
    q_position: np.ndarray
    q_orientation: np.ndarray
    true_q: np.ndarray | None = None
    true_wrench: np.ndarray | None = None
    true_tensions: np.ndarray | None = None
    true_tip_position: np.ndarray | None = None
    true_tip_rotation: np.ndarray | None = None
    _n: int = field(init=False, repr=False, default=0)

    def __post_init__(self) -> None:
        self.time = np.asarray(self.time, dtype=float)
        if self.time.ndim != 1 or self.time.size == 0:
            raise ValueError(f"time must have shape (N,) with N >= 1, got {self.time.shape}")
        n = self.time.size
        if not np.all(np.isfinite(self.time)) or np.any(np.diff(self.time) <= 0):
            raise ValueError("time must be finite and strictly increasing")
        for name, shape in (("tip_position", (n, 3)), ("tip_rotation", (n, 3, 3)),
                            ("tensions", (n, 3)), ("q_position", (n, 3)), ("q_orientation", (n, 3)),
                            ("true_q", (n, 3)), ("true_wrench", (n, 6)), ("true_tensions", (n, 3)),
                            ("true_tip_position", (n, 3)), ("true_tip_rotation", (n, 3, 3))):
            value = getattr(self, name)
            if value is None and name.startswith("true_"):
                continue
            setattr(self, name, _vec(name, value, shape))
        given = [getattr(self, k) is not None for k in _TRUTH_FIELDS]
        if any(given) and not all(given):
            raise ValueError(f"truth fields {_TRUTH_FIELDS} must be all given or all None")
        self._n = n

    @property
    def has_truth(self) -> bool:
        return self.true_q is not None

    def __len__(self) -> int:
        return self._n

    @classmethod
    def from_measurements(cls, measurements) -> "MeasurementLog":
        """Stack a sequence of :class:`Measurement` (truth kept if every sample has it)."""
        ms = list(measurements)
        if not ms:
            raise ValueError("measurements must contain at least one Measurement")
        has_truth = all(m.truth is not None for m in ms)
        return cls(
            time=np.array([m.time for m in ms]),
            tip_position=np.array([m.tip_position for m in ms]),
            tip_rotation=np.array([m.tip_rotation for m in ms]),
            tensions=np.array([m.tensions for m in ms]),
            q_position=np.array([m.q_position for m in ms]),
            q_orientation=np.array([m.q_orientation for m in ms]),
            true_q=np.array([m.truth.q for m in ms]) if has_truth else None,
            true_wrench=np.array([m.truth.wrench for m in ms]) if has_truth else None,
            true_tensions=np.array([m.truth.tensions for m in ms]) if has_truth else None,
            true_tip_position=np.array([m.truth.tip_position for m in ms]) if has_truth else None,
            true_tip_rotation=np.array([m.truth.tip_rotation for m in ms]) if has_truth else None,
        )

    def __getitem__(self, i: int) -> Measurement:
        """Sample i as a :class:`Measurement`."""
        truth = None
        if self.has_truth:
            truth = Truth(q=self.true_q[i], wrench=self.true_wrench[i], tensions=self.true_tensions[i],
                          tip_position=self.true_tip_position[i], tip_rotation=self.true_tip_rotation[i])
        return Measurement(time=self.time[i], tip_position=self.tip_position[i],
                           tip_rotation=self.tip_rotation[i], tensions=self.tensions[i],
                           q_position=self.q_position[i], q_orientation=self.q_orientation[i],
                           truth=truth)
