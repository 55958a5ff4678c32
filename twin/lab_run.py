"""A pushed run of the twin sampled by the lab, in compiled blocks of lab samples.

:func:`run_push` is :meth:`twin.Twin.run` with the end disc pushed by a :class:`TipPush`
set after every sample, the samples taken in compiled blocks (``twin.lab_kernel.lab_block``)
between the caller's block boundaries (its frames, its checks) instead of a Python callback
per sample. Its numbers are those of the per-sample loop :func:`run_push_reference` (the
test reference, and the replay that names a failure): the same steps, readouts and noise
stream (drawn ``NOISE_ROWS`` samples at a time; nothing else may draw from the twin's
generator meanwhile).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from models.validation import boolean, choice, number, vector

from . import mjc
from .errors import SimulationDiverged
from .lab_kernel import DIVERGED, OK, PUSH_RAMP, PUSH_STEP, SUM_MAX, lab_block, push_magnitude
from .sensors import LabRecord, bends_from_rotations
from .step_kernel import LAW_GIVEN

__all__ = ["TipPush", "sample_schedule", "run_push", "run_push_reference", "NOISE_ROWS"]

NOISE_ROWS = 512   # lab samples per noise draw


@dataclass(frozen=True)
class TipPush:
    """A push on the end-disc centre: after the lab sample at twin time t the tip wrench becomes
    [f(t − origin + lead − start)·direction, 0] until the next sample.

    f(τ), N: ``"ramp"``: F·clip(τ/T_r, 0, 1), × (1 − clip((τ − T_r − T_h)/T_r, 0, 1)) with ``unload``;
    ``"step"``: F for τ ≥ 0 (0 again from T_r + T_h on with ``unload``); 0 before.

    Attributes: direction (3,) base frame (|·| = 1 for F in N); force_max F N in [0, 1e3]; ramp_s T_r s > 0;
    hold_s T_h s >= 0; unload; profile; origin, lead, start s (the push start is origin + start − lead).
    """

    direction: tuple
    force_max: float
    ramp_s: float
    hold_s: float = 0.0
    unload: bool = False
    profile: str = "ramp"
    origin: float = 0.0
    lead: float = 0.0
    start: float = 0.0

    PROFILES = ("ramp", "step")

    def __post_init__(self) -> None:
        d = vector("direction", self.direction, 3, -1.0, 1.0)
        object.__setattr__(self, "direction", tuple(d.tolist()))
        number("force_max", self.force_max, 0.0, 1e3)
        number("ramp_s", self.ramp_s, 0.0, lo_open=True)
        number("hold_s", self.hold_s, 0.0)
        boolean("unload", self.unload)
        choice("profile", self.profile, self.PROFILES)
        for name in ("origin", "lead", "start"):
            number(name, getattr(self, name))

    @property
    def kind(self) -> int:
        """PUSH_STEP or PUSH_RAMP: the profile as ``lab_block`` codes it."""
        return PUSH_STEP if self.profile == "step" else PUSH_RAMP

    def kernel_args(self) -> np.ndarray:
        """(8,) the push row of ``lab_block``."""
        return np.array([self.kind, self.origin, self.lead, self.start, self.force_max, self.ramp_s, self.hold_s,
                         1.0 if self.unload else 0.0])


def sample_schedule(twin, duration: float) -> tuple[int, int, object]:
    """(number of lab samples due within ``duration`` s from now, the end step, due_step(k) -> step)."""
    if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not 0 <= duration <= 1e6:
        raise ValueError(f"duration = {duration!r} is out of range: allowed [0, 1e6] s")
    h, period = twin.model.opt.timestep, 1.0 / twin.options.mocap_rate
    end = round((twin.time + duration) / h)  # in steps
    twin._next_sample = max(twin._next_sample, math.ceil(twin.time / period - 1e-9))

    def due_step(k: int) -> int:  # step index of sample k
        return math.ceil(k * period / h - 1e-9)

    last = max(twin._next_sample - 1, int(end * h / period) + 2)  # the last sample due by `end`
    while last >= twin._next_sample and due_step(last) > end:
        last -= 1
    return last - twin._next_sample + 1, end, due_step


def _set_push(twin, push: TipPush, time: float) -> None:
    f = float(_magnitude(push, time))
    twin.set_tip_wrench(np.array([f * d for d in push.direction] + [0.0, 0.0, 0.0]))


def _magnitude(push: TipPush, time: float) -> float:
    return push_magnitude(push.kind, ((time - push.origin) + push.lead) - push.start, push.force_max, push.ramp_s,
                          push.hold_s, push.unload)


def run_push_reference(twin, duration: float, push: TipPush, *, on_block=None) -> LabRecord:
    """:func:`run_push` one sample at a time in Python (``Twin.measure``, ``set_tip_wrench``): every
    sample its own block."""
    count, end, due_step = sample_schedule(twin, duration)
    h = twin.model.opt.timestep
    record = LabRecord(count)
    for _ in range(count):
        due, now = due_step(twin._next_sample), round(twin.time / h)
        if due > now:
            twin._step(due - now)
        record.append(twin.measure())
        twin._next_sample += 1
        _set_push(twin, push, twin.time)
        if on_block is not None:
            on_block(twin, record, len(record) - 1, len(record))
    now = round(twin.time / h)
    if end > now:
        twin._step(end - now)
    return record


def _compiled(twin) -> bool:
    """The twin steps in ``run_steps`` (``Twin._advance``) and Lc sums at most ``SUM_MAX`` axial joints."""
    m = twin.model
    return (twin._law != LAW_GIVEN and len(twin._axial_q) <= SUM_MAX
            and (twin._material is not None or twin._mu > 0.0 or twin._dk_any
                 or bool(np.any(m.tendon_armature[twin._cable] > 0.0))))


def run_push(twin, duration: float, push: TipPush, *, block_end=None, on_block=None) -> LabRecord:
    """:meth:`twin.Twin.run_push` (its docstring)."""
    count, end, due_step = sample_schedule(twin, duration)
    m, d, lab, view = twin.model, twin.data, twin._lab, twin._view
    h, period = float(m.opt.timestep), 1.0 / twin.options.mocap_rate
    steps_first = count > 0 and due_step(twin._next_sample) > round(twin.time / h)
    if not _compiled(twin) or not (twin._gauge_fresh or steps_first):   # the gauge is the last step's
        return run_push_reference(twin, duration, push, on_block=on_block)
    record = LabRecord(count)
    b = record._buf
    out = (b["time"], b["tip_position"], b["tensions"], np.empty(count), b["true_wrench"], b["true_tensions"],
           b["true_tip_position"], b["true_tip_rotation"].reshape(count, 9))   # rows written by lab_block
    lc = out[3]
    last = np.zeros(5)
    if lab._last is not None:
        last[0], last[1], last[2:] = 1.0, lab._last[0], lab._last[1]
    loop = (float(twin._mu), _CHUNK, mjc.KINEMATICS, mjc.SENSOR_POS, mjc.QUAT2MAT, mjc.SET_STATE, mjc.GET_STATE,
            m._address, d._address, view._address, view.qpos, view.sensordata, d.qpos, d.qvel, d.warning.number,
            twin._cables.gauge)
    pose = (period, h, twin._tip_sensors[0], twin._tip_sensors[1], np.asarray(twin._axial_q, dtype=np.int64),
            np.empty(len(twin._axial_q)), float(twin.robot.length), int(twin._discs[-1]), d.xfrc_applied,
            twin._disc_wrench[-1])
    gauges = (float(lab.time_skew), lab.gauge_gain, lab.gauge_offset, last, push.kernel_args(),
              np.asarray(push.direction, dtype=float))
    status, tbuf = np.zeros(3, dtype=np.int64), np.zeros(1)
    tail = (*out, status, tbuf)
    derived = [0, None, 0]   # rows derived so far; the noise rotations of the draw from row derived[2] on

    def derive() -> None:    # β, γ, Lc and the measured orientation of the rows filled since (_finish)
        lo, hi = derived[0], record._n
        if hi > lo:
            _finish(record, lo, hi, lc, derived[1][lo - derived[2]:hi - derived[2]])
            derived[0] = hi

    qpos, b_time, b_true_tensions = d.qpos, b["time"], b["true_tensions"]
    i = 0
    try:
        while i < count:
            rows = min(count - i, NOISE_ROWS)
            noise, noise_rot = lab.noise_block(twin.rng, rows)
            derived[1:] = noise_rot, i
            saved, first, taken = twin._checkpoint(), twin._next_sample, 0   # the draw's start, for a replay
            j = 0
            while j < rows:
                nxt, slack = block_end() if block_end is not None else (math.inf, 0.0)
                start = i + j
                t = lab_block(twin._kargs, float(d.time), *loop, twin._next_sample, start, rows - j, *pose,
                              noise[j:], *gauges, float(nxt), float(slack), *tail)
                done, steps, flag = status.tolist()
                if flag != OK:   # the replay takes (and counts) the draw's steps again
                    twin._count_steps(-taken)
                    block_first, twin._next_sample = twin._next_sample, first
                    try:
                        _replay(twin, saved, push, j + done, flag)
                    finally:
                        twin._next_sample = block_first
                taken += steps
                twin._count_steps(steps)
                twin._gauge_fresh, twin._synced = True, None
                if twin._mu > 0.0:
                    d.time = t
                twin._view_key = [d.time, qpos.copy(), False]
                twin._next_sample += done
                stop = start + done
                record._n, record._pending = stop, derive   # derived on the record's first read or after the draw
                if on_block is not None:
                    on_block(twin, record, start, stop)
                j += done
            if record._pending is not None:
                record._complete()
            i += rows
    finally:   # the gauges' previous sample: the last one recorded (lab_block's `last`, as Lab._skewed keeps it)
        if record._n > 0:
            lab._last = (float(b_time[record._n - 1]), b_true_tensions[record._n - 1].copy())
    now = round(twin.time / h)
    if end > now:
        twin._step(end - now)
    return record


_CHUNK = 500   # Twin._step's steps between divergence checks


def _finish(record: LabRecord, start: int, stop: int, lc: np.ndarray, noise_rot: np.ndarray) -> None:
    """Rows start..stop of the record: β, γ and Lc of the truth, the measured orientation R·exp([ω]×)
    (row by row the same numbers for any split of the rows into calls)."""
    b = record._buf
    rot = b["true_tip_rotation"][start:stop]
    q = b["true_q"][start:stop]
    q[:, 0], q[:, 1] = bends_from_rotations(rot)
    q[:, 2] = lc[start:stop]
    b["tip_rotation"][start:stop] = np.matmul(rot, noise_rot)


def _replay(twin, saved: tuple, push: TipPush, done: int, flag: int) -> None:
    """Back to the checkpoint ``saved`` (the twin's next sample is the one after it) and its ``done``
    samples, then the failing one, again one by one in Python, which raises the failure
    (:class:`twin.errors.SimulationDiverged` or the truth's ValueError) at the same step."""
    twin._restore(saved)
    twin._disc_wrench[-1] = twin.data.xfrc_applied[twin._discs[-1]]
    h = twin.model.opt.timestep
    _, _, due_step = sample_schedule(twin, 0.0)
    for k in range(twin._next_sample, twin._next_sample + done + 1):
        due, now = due_step(k), round(twin.time / h)
        if due > now:
            twin._step(due - now)
        twin.truth()
        _set_push(twin, push, twin.time)
    what = "divergence" if flag == DIVERGED else "non-finite readout"
    raise SimulationDiverged(twin.time, "", f"{what} in a compiled block not reproduced on replay")
