"""The lab-sample loop in compiled code: per sample the steps, the truth, the lab's gauges, the push.

:func:`lab_block` runs consecutive lab samples of :meth:`twin.Twin.run_push` in one call:
per sample the physics steps up to its due step (:func:`twin.step_kernel.run_steps`, chunks
of at most ``chunk`` steps, ``d->time`` after each as the Python loop leaves it), the
divergence check (a new MuJoCo warning or a non-finite q̇), the readouts on the readout copy
of the data (``mj_kinematics``, ``mj_sensorPos``, ``mju_quat2Mat``: the
same C functions :meth:`twin.Twin.truth` calls), Lc = L0 + Σ axial in numpy's summation
order (:func:`models.numpy_sum.block_sum`, up to ``SUM_MAX`` elements), the gauges' reading gain·T(t − skew) +
offset + noise from a noise row drawn beforehand (twin/sensors.py, ``Lab``), and the tip force of the push
for the next interval (:func:`push_magnitude`). It stops after the sample that opens a
frame slot, so the caller draws the frame and runs its callbacks between calls.

What numpy computes with BLAS or its own vectorised transcendentals (the noise rotation,
β and γ, the measured orientation) stays in numpy, over a block of samples
(``Lab.noise_block``, ``bends_from_rotations``): the same numbers as per sample.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from models.numpy_sum import BLOCK, block_sum

from . import mjc
from .step_kernel import run_steps

__all__ = ["PUSH_RAMP", "PUSH_STEP", "push_magnitude", "SUM_MAX", "lab_block", "OK", "DIVERGED",
           "NOT_FINITE"]

#: push profiles of :func:`push_magnitude`
PUSH_RAMP, PUSH_STEP = 0, 1
#: status of :func:`lab_block`
OK, DIVERGED, NOT_FINITE = 0, 1, 2


@numba.njit(cache=True, _nrt=False)
def _clip01(x):
    """min(max(x, 0), 1) with Python's max / min: the first argument unless the second is strictly
    beyond it (so −0.0 stays −0.0, as ``min(max(x, 0.0), 1.0)`` in Python)."""
    y = 0.0 if 0.0 > x else x
    return 1.0 if 1.0 < y else y


@numba.njit(cache=True, _nrt=False)
def push_magnitude(kind, t, force_max, ramp_s, hold_s, unload):
    """Push magnitude, N, at t s after the push start: the ramp F·clip(t/T_r) (× (1 − clip((t − T_r −
    T_h)/T_r)) when unloading) or the step F·[t ≥ 0] (0 from T_r + T_h on when unloading)."""
    if kind == PUSH_STEP:
        f = force_max if t >= 0.0 else 0.0
        return 0.0 if unload and t >= ramp_s + hold_s else f
    f = force_max * _clip01(t / ramp_s)
    if unload:
        f = f * (1.0 - _clip01((t - ramp_s - hold_s) / ramp_s))
    return f


#: the most terms :func:`models.numpy_sum.block_sum` adds in one block (numpy splits longer sums in halves)
SUM_MAX = BLOCK


@numba.njit(cache=True, _nrt=False)
def _finite(a, n):
    for i in range(n):
        if not math.isfinite(a[i]):
            return False
    return True


@numba.njit(cache=True)
def lab_block(kargs, time, mu, chunk, f_kin, f_sens, f_quat, f_set, f_get, m, d, view, view_qpos, sensordata, qpos, qvel,
              warnings, gauge, k0, i0, rows, period, h, tip_pos, tip_quat, axial_q, axial, length, disc, xfrc,
              disc_wrench, noise, skew, gain, offset, last, push, direction, frame_next, frame_slack, out_time,
              out_p, out_tensions, out_lc, out_w, out_tt, out_tp, out_tr, status, tbuf):
    """Lab samples k0, k0 + 1, ... into record rows i0, ... (at most ``rows``); returns the time after them.

    kargs: :func:`twin.step_kernel.run_steps`'s arguments after n and before time. mu: the friction
    coefficient (> 0: the loop returns the time, written to ``d->time`` by ``mj_setState``; else
    ``mj_step2`` advances ``d->time``, read back by ``mj_getState``); chunk: at most this many steps
    per ``run_steps`` call. f_*: addresses of mj_kinematics, mj_sensorPos, mju_quat2Mat,
    mj_setState, mj_getState; m, d, view: MjModel / MjData / readout MjData addresses, view_qpos and
    sensordata the readout copy's arrays; warnings (mjNWARNING,) int: d->warning[].number.
    Sample k is due at step ⌈k·period/h − 1e-9⌉. tip_pos, tip_quat: sensordata addresses of the tip
    pose sensors; axial_q (N,) qpos addresses, axial (N,) scratch; disc: end-disc body id, xfrc
    d->xfrc_applied (nbody, 6), disc_wrench (6,) the twin's record of the end disc's wrench.
    noise (rows, 9): σ-scaled normals, row j for sample k0 + j (position, orientation, tension);
    skew, gain (3,), offset (3,): the gauges; last (5,) [1 if a previous sample, its time, its true
    tensions (3,)], updated. push (8,): [kind PUSH_*, origin s, lead s, start s, force_max N, ramp_s s,
    hold_s s, unload 0/1]: after the sample at time t the end disc's wrench becomes [f·direction, 0],
    f = push_magnitude(t − origin + lead − start) (:class:`twin.lab_run.TipPush`); direction (3,).
    A block ends after the first sample whose time − origin + frame_slack ≥ frame_next.
    out_*: the record's rows (time, measured position, measured tensions, Lc, true wrench, true
    tensions, true position, true rotation (·, 9)). status (3,) int64 out: [samples done, steps
    taken, OK / DIVERGED / NOT_FINITE]; on DIVERGED the failing sample's steps were taken, on
    NOT_FINITE its readout is not written. tbuf (1,) scratch.
    """
    nq = qpos.shape[0]
    n_ax = axial_q.shape[0]
    kind, origin, lead, start = int(push[0]), push[1], push[2], push[3]
    force_max, ramp_s, hold_s, unload = push[4], push[5], push[6], push[7] != 0.0
    status[0], status[1], status[2] = 0, 0, OK
    for j in range(rows):
        k, i = k0 + j, i0 + j
        due = math.ceil(k * period / h - 1e-9)
        now = np.rint(time / h)
        left = int(due - now)
        if left > 0:
            before = 0
            for w in range(warnings.shape[0]):
                before += warnings[w]
            while left > 0:
                n = min(left, chunk)
                time = run_steps(n, *kargs, time)
                if mu > 0.0:                                 # the loop integrated itself: t → d->time
                    tbuf[0] = time
                    mjc.call_state(f_set, m, d, tbuf.ctypes.data, mjc.STATE_TIME)
                else:                                        # mj_step2 advanced d->time
                    mjc.call_state(f_get, m, d, tbuf.ctypes.data, mjc.STATE_TIME)
                    time = tbuf[0]
                status[1] += n
                left -= n
                after = 0
                for w in range(warnings.shape[0]):
                    after += warnings[w]
                if after != before or not _finite(qvel, qvel.shape[0]):
                    status[0], status[2] = j, DIVERGED
                    return time
        for q in range(nq):                                  # the readout copy at this pose
            view_qpos[q] = qpos[q]
        mjc.call_md(f_kin, m, view)
        mjc.call_md(f_sens, m, view)
        mjc.call_md(f_quat, out_tr[i].ctypes.data, sensordata.ctypes.data + np.uint64(8 * tip_quat))
        for a in range(n_ax):
            axial[a] = qpos[axial_q[a]]
        lc = length + block_sum(axial, 0, n_ax)
        ok = math.isfinite(lc) and _finite(gauge, 3) and _finite(out_tr[i], 9)
        for c in range(3):
            ok = ok and math.isfinite(sensordata[tip_pos + c])
        if not ok:
            status[0], status[2] = j, NOT_FINITE
            return time
        out_time[i], out_lc[i] = time, lc
        dt = time - last[1]
        skewed = skew != 0.0 and last[0] != 0.0 and 0.0 < dt <= 1.5 * period
        for c in range(3):
            p = sensordata[tip_pos + c]
            out_tp[i, c] = p
            out_p[i, c] = p + noise[j, c]
            tension = gauge[c]
            out_tt[i, c] = tension
            if skewed:                                       # T(t − skew) on the line through T_{k−1}, T_k
                tension = tension - (tension - last[2 + c]) * (skew / dt)
            out_tensions[i, c] = gain[c] * tension + offset[c] + noise[j, 6 + c]
            last[2 + c] = gauge[c]
        last[0], last[1] = 1.0, time
        for c in range(6):
            out_w[i, c] = disc_wrench[c]
        t = time - origin                                    # the push for the next interval
        f = push_magnitude(kind, t + lead - start, force_max, ramp_s, hold_s, unload)
        for c in range(6):
            disc_wrench[c] = f * direction[c] if c < 3 else 0.0
            xfrc[disc, c] = disc_wrench[c]
        status[0] = j + 1
        if t + frame_slack >= frame_next:
            return time
    return time
