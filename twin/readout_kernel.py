"""The drawing's geometry gathered from MuJoCo's frames in one compiled call.

:func:`gather_geometry` is :meth:`twin.readouts.TwinReadouts.geometry` after the pose stages
ran (``_posed(tendons=True)``): it copies the frames and the tip pose sensors out of an MjData's
arrays into new arrays and computes the weight hooks with the same operations as the per-item
readouts (``tip_pose``, ``backbone_points``, ``disc_poses``, ``cable_paths``, the test
references), so the numbers are the same bit for bit; the rotation of the tip is MuJoCo's own
``mju_quat2Mat`` called by address. :func:`posed_geometry` is the whole readout in the common
case of a run's frame (the readout copy posed at the data's qpos by the compiled lab blocks):
the check that qpos is unchanged, the tendon stages and the gathering in one call.
"""

from __future__ import annotations

import numba
import numpy as np

from . import mjc

__all__ = ["posed_geometry", "gather_geometry"]


@numba.njit(cache=True)
def gather_geometry(f_quat, xpos, xmat, site_xpos, sensordata, ten_length, elements, tip_site, discs, route, cable,
                    tip_pos, tip_quat, hook_base):
    """(tip position (3,), tip rotation (3, 3), backbone (N + 2, 3), disc centres (n + 1, 3), disc
    rotations (n + 1, 3, 3), cables (3, n + 2, 3)), m, base frame.

    f_quat: address of ``mju_quat2Mat``; xpos (nbody, 3), xmat (nbody, 9), site_xpos (nsite, 3),
    sensordata, ten_length (ntendon,): an MjData's arrays at the pose; elements (N,), discs (n,) body
    ids; tip_site: the end-disc centre site; route (3, n + 1) site ids of each cable's holes; cable (3,)
    tendon ids; tip_pos, tip_quat: sensordata addresses of the tip pose sensors; hook_base:
    WEIGHT_DROP + L0, m. Hook of cable j: hole 0 − (hook_base − l_j)·ẑ.
    """
    n_el, n = elements.shape[0], discs.shape[0]
    p = np.empty(3)
    for c in range(3):
        p[c] = sensordata[tip_pos + c]
    r = np.empty((3, 3))
    mjc.call_md(f_quat, r.ctypes.data, sensordata.ctypes.data + np.uint64(8 * tip_quat))
    backbone = np.zeros((n_el + 2, 3))
    for i in range(n_el):
        for c in range(3):
            backbone[i + 1, c] = xpos[elements[i], c]
    for c in range(3):
        backbone[n_el + 1, c] = site_xpos[tip_site, c]
    centers = np.zeros((n + 1, 3))
    rotations = np.zeros((n + 1, 3, 3))
    for c in range(3):
        rotations[0, c, c] = 1.0
    for i in range(n):
        b = discs[i]
        for c in range(3):
            centers[i + 1, c] = xpos[b, c]
        for a in range(3):
            for c in range(3):
                rotations[i + 1, a, c] = xmat[b, 3 * a + c]
    n_cables, n_holes = route.shape
    cables = np.empty((n_cables, n_holes + 1, 3))
    for j in range(n_cables):
        drop = hook_base - ten_length[cable[j]]
        for k in range(n_holes):
            for c in range(3):
                cables[j, k + 1, c] = site_xpos[route[j, k], c]
        for c in range(3):                                   # hole 0 − drop·ẑ, as hole − drop·[0, 0, 1]
            cables[j, 0, c] = site_xpos[route[j, 0], c] - drop * (1.0 if c == 2 else 0.0)
    return p, r, backbone, centers, rotations, cables


@numba.njit(cache=True)
def posed_geometry(key_qpos, qpos, tendons_done, f_com, f_tendon, m, view, f_quat, xpos, xmat, site_xpos, sensordata,
                   ten_length, elements, tip_site, discs, route, cable, tip_pos, tip_quat, hook_base):
    """:func:`gather_geometry` on the readout copy ``view`` posed at ``key_qpos``, if that is still the
    data's ``qpos`` (element by element ==, as ``np.array_equal``); first its tendons (``mj_comPos``,
    ``mj_tendon`` at addresses f_com, f_tendon; m, view: MjModel / MjData addresses) unless
    ``tendons_done``. Returns (True, the geometry), or (False, empty arrays) with nothing done when
    qpos changed."""
    for q in range(qpos.shape[0]):
        if not key_qpos[q] == qpos[q]:
            e2, e3 = np.empty((0, 3)), np.empty((0, 3, 3))
            return False, np.empty(0), e2, e2, e2, e3, e3
    if not tendons_done:
        mjc.call_md(f_com, m, view)
        mjc.call_md(f_tendon, m, view)
    p, r, backbone, centers, rotations, cables = gather_geometry(
        f_quat, xpos, xmat, site_xpos, sensordata, ten_length, elements, tip_site, discs, route, cable, tip_pos,
        tip_quat, hook_base)
    return True, p, r, backbone, centers, rotations, cables
