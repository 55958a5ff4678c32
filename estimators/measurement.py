"""What the lab measures at one instant — raw sensor readings — and any truth beside it.

A sample is what the sensors give: time, the end-disc pose from motion capture and the
gauge tensions. The configuration q = [β, γ, Lc] the estimators work on is derived here,
on the estimators' side, with the constant-curvature inverse (``estimators.kinematics``):
``q_position`` from the tip position only (as the paper), ``q_orientation`` from the
end-disc orientation (Lc from the position).

Truth is optional and may be partial: a simulation gives all of it, a lab with a
reference force/torque sensor gives the wrench alone, a plain lab log none. numpy only.
"""

from __future__ import annotations

import copy
from dataclasses import InitVar, dataclass, field
from functools import cached_property

import numpy as np

from models.validation import array

from .kinematics import q_from_tip_pose, q_from_tip_position

__all__ = ["Truth", "Measurement", "MeasurementLog", "TRUTH_FIELDS"]

# Truth attribute -> its shape per sample
_TRUTH_SHAPES = {"q": (3,), "wrench": (6,), "tensions": (3,), "tip_position": (3,), "tip_rotation": (3, 3)}
TRUTH_FIELDS = tuple(f"true_{k}" for k in _TRUTH_SHAPES)


@dataclass(frozen=True)
class Truth:
    """Ground truth or reference readings at one instant; every field may be None.

    Attributes:
        q: (3,) [beta rad, gamma rad, Lc m].
        wrench: (6,) external wrench on the end-disc centre [F N, M N·m], base frame
            (a reference force/torque sensor gives this alone).
        tensions: (3,) N, true cable tensions.
        tip_position: (3,) m, base frame.
        tip_rotation: (3, 3) end-disc orientation, columns = disc axes in base frame.
    """

    q: np.ndarray | None = None
    wrench: np.ndarray | None = None
    tensions: np.ndarray | None = None
    tip_position: np.ndarray | None = None
    tip_rotation: np.ndarray | None = None

    def __post_init__(self) -> None:
        for name, shape in _TRUTH_SHAPES.items():
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, array(f"truth.{name}", value, shape))


@dataclass(frozen=True)
class Measurement:
    """One sample of the lab's sensors.

    Attributes:
        time: s.
        tip_position: (3,) m, mocap end-disc centre, base frame.
        tip_rotation: (3, 3) mocap end-disc orientation (columns = disc axes), base frame.
        tensions: (3,) N, tension-gauge readings of cables 1..3 (>= 0 expected).
        truth: :class:`Truth` (possibly partial), or None for a plain lab sample.
        q_position: (3,) q from the tip position only (derived on first use).
        q_orientation: (3,) q from the end-disc orientation, Lc from the position (derived on first use).
    """

    time: float
    tip_position: np.ndarray
    tip_rotation: np.ndarray
    tensions: np.ndarray
    truth: Truth | None = None

    def __post_init__(self) -> None:
        t = float(self.time)
        if not np.isfinite(t):
            raise ValueError(f"time must be finite, got {self.time!r}")
        object.__setattr__(self, "time", t)
        for name, shape in (("tip_position", (3,)), ("tip_rotation", (3, 3)), ("tensions", (3,))):
            object.__setattr__(self, name, array(name, getattr(self, name), shape))
        if self.truth is not None and not isinstance(self.truth, Truth):
            raise ValueError(f"truth must be a Truth or None, got {type(self.truth).__name__}")

    @cached_property
    def q_position(self) -> np.ndarray:
        return q_from_tip_position(self.tip_position)

    @cached_property
    def q_orientation(self) -> np.ndarray:
        return q_from_tip_pose(self.tip_position, self.tip_rotation)


@dataclass
class MeasurementLog:
    """A time series of measurements as stacked arrays (struct of arrays).

    Attributes (N samples):
        time: (N,) s, strictly increasing.
        tip_position: (N, 3) m;  tip_rotation: (N, 3, 3);  tensions: (N, 3) N.
        true_q: (N, 3), true_wrench: (N, 6), true_tensions: (N, 3), true_tip_position: (N, 3),
        true_tip_rotation: (N, 3, 3): each given or None (a reference wrench alone is fine).
        q_position, q_orientation: (N, 3), derived from the pose at construction.
    """

    time: np.ndarray
    tip_position: np.ndarray
    tip_rotation: np.ndarray
    tensions: np.ndarray
    true_q: np.ndarray | None = None
    true_wrench: np.ndarray | None = None
    true_tensions: np.ndarray | None = None
    true_tip_position: np.ndarray | None = None
    true_tip_rotation: np.ndarray | None = None
    q_position: np.ndarray = field(init=False, repr=False)
    q_orientation: np.ndarray = field(init=False, repr=False)
    copy: InitVar[bool] = True  # False: adopt float64 arrays as they are (no copy of a long log)

    def __post_init__(self, copy: bool = True) -> None:
        self.time = np.asarray(self.time, dtype=float)
        if self.time.ndim != 1 or self.time.size == 0:
            raise ValueError(f"time must have shape (N,) with N >= 1, got {self.time.shape}")
        n = self.time.size
        if not np.all(np.isfinite(self.time)) or np.any(np.diff(self.time) <= 0):
            raise ValueError("time must be finite and strictly increasing")
        for name, shape in (("tip_position", (n, 3)), ("tip_rotation", (n, 3, 3)), ("tensions", (n, 3))):
            setattr(self, name, array(name, getattr(self, name), shape, copy=copy))
        for key, shape in _TRUTH_SHAPES.items():
            name = f"true_{key}"
            if getattr(self, name) is not None:
                setattr(self, name, array(name, getattr(self, name), (n, *shape), copy=copy))
        self.q_position = q_from_tip_position(self.tip_position)
        self.q_orientation = q_from_tip_pose(self.tip_position, self.tip_rotation)

    @property
    def has_truth(self) -> bool:
        """True if any truth field is given."""
        return any(getattr(self, k) is not None for k in TRUTH_FIELDS)

    def __len__(self) -> int:
        return self.time.size

    def segment(self, start: int, stop: int) -> "MeasurementLog":
        """Samples [start, stop) as a log sharing this one's arrays (views, q included: the
        same numbers as the whole log's rows, nothing recomputed or copied)."""
        n = self.time.size
        if not (isinstance(start, (int, np.integer)) and isinstance(stop, (int, np.integer)) and 0 <= start < stop <= n):
            raise ValueError(f"segment [{start!r}, {stop!r}) is out of range: need 0 <= start < stop <= {n}")
        out = copy.copy(self)
        for name in ("time", "tip_position", "tip_rotation", "tensions", "q_position", "q_orientation", *TRUTH_FIELDS):
            value = getattr(self, name)
            if value is not None:
                setattr(out, name, value[start:stop])
        return out

    @classmethod
    def from_measurements(cls, measurements) -> "MeasurementLog":
        """Stack a sequence of :class:`Measurement`; a truth field is kept if every sample has it."""
        ms = list(measurements)
        if not ms:
            raise ValueError("measurements must contain at least one Measurement")
        truth = {}
        for key in _TRUTH_SHAPES:
            values = [None if m.truth is None else getattr(m.truth, key) for m in ms]
            truth[f"true_{key}"] = None if any(v is None for v in values) else np.array(values)
        return cls(time=np.array([m.time for m in ms]), tip_position=np.array([m.tip_position for m in ms]),
                   tip_rotation=np.array([m.tip_rotation for m in ms]),
                   tensions=np.array([m.tensions for m in ms]), **truth)

    def __getitem__(self, i: int) -> Measurement:
        """Sample i as a :class:`Measurement` (its q taken from this log)."""
        truth = None
        if self.has_truth:
            truth = Truth(**{k: None if getattr(self, f"true_{k}") is None else getattr(self, f"true_{k}")[i]
                             for k in _TRUTH_SHAPES})
        m = Measurement(time=self.time[i], tip_position=self.tip_position[i],
                        tip_rotation=self.tip_rotation[i], tensions=self.tensions[i], truth=truth)
        m.__dict__["q_position"] = self.q_position[i]
        m.__dict__["q_orientation"] = self.q_orientation[i]
        return m
