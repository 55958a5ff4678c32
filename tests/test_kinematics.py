"""Constant-curvature kinematics against finite differences, geometry and exact inverses."""

import math

import numpy as np
import pytest

from estimators import kinematics as kin

L0, D = 0.37, 0.025


def _poses():
    rng = np.random.default_rng(20240601)
    fixed = [[1e-9, 0.3, 0.36], [1.5, -2.0, 0.37], [0.0, 1.1, 0.35], [-0.7, 0.4, 0.36]]
    rand = np.column_stack([rng.uniform(0.01, 2.5, 6), rng.uniform(-math.pi, math.pi, 6),
                            rng.uniform(0.3, 0.4, 6)])
    return np.vstack([fixed, rand])


def _vee(w):
    return np.array([w[2, 1] - w[1, 2], w[0, 2] - w[2, 0], w[1, 0] - w[0, 1]]) / 2


def _rel(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


@pytest.mark.parametrize("q", _poses())
def test_jacobian_matches_central_differences(q):
    j = kin.jacobian(q)
    jp, jw = np.zeros((3, 3)), np.zeros((3, 3))
    r0 = kin.tip_rotation(q)
    for i, h in enumerate([1e-6, 1e-6, 1e-7]):
        e = np.zeros(3)
        e[i] = h
        jp[:, i] = (kin.tip_position(q + e) - kin.tip_position(q - e)) / (2 * h)
        rdot = (kin.tip_rotation(q + e) - kin.tip_rotation(q - e)) / (2 * h)
        jw[:, i] = _vee(rdot @ r0.T)  # ω^ = Ṙ Rᵀ
    assert _rel(j[:3], jp) <= 1e-6
    assert _rel(j[3:], jw) <= 1e-6


def test_jacobian_batch_equals_single():
    qs = _poses()
    jb = kin.jacobian(qs)
    assert jb.shape == (len(qs), 6, 3)
    for q, j in zip(qs, jb):
        np.testing.assert_allclose(j, kin.jacobian(q), rtol=1e-14, atol=1e-16)
    assert kin.jacobian(qs.reshape(2, 5, 3)).shape == (2, 5, 6, 3)


def test_straight_limit_is_exact_and_continuous():
    lc = 0.36
    np.testing.assert_array_equal(kin.tip_position([0.0, 0.7, lc]), [0, 0, lc])
    np.testing.assert_array_equal(kin.tip_rotation([0.0, 0.7, lc]), np.eye(3))
    j0 = kin.jacobian([0.0, 0.7, lc])
    # analytic limits: ∂P/∂β = Lc (cγ, sγ, 0)/2, ∂P/∂γ = 0, ∂P/∂Lc = e_z, ω_β = n, ω_γ = 0
    np.testing.assert_allclose(j0[:3, 0], lc * np.array([math.cos(0.7), math.sin(0.7), 0]) / 2, atol=1e-16)
    np.testing.assert_allclose(j0[:, 1], 0.0, atol=0)
    np.testing.assert_allclose(j0[3:, 0], [-math.sin(0.7), math.cos(0.7), 0], atol=1e-16)
    for b in (1e-12, 1e-9, 1e-6, 0.999999, 1.000001):
        jb = kin.jacobian([b, 0.7, lc])
        assert np.all(np.isfinite(jb))
    # across the series switch of (x − sin x)/x³ at |x| = 1: no jump beyond rounding
    lo, hi = kin.jacobian([1 - 1e-12, 0.7, lc]), kin.jacobian([1 + 1e-12, 0.7, lc])
    assert np.max(np.abs(hi - lo)) < 1e-11


def test_arc_geometry():
    """Points lie on a circle of radius Lc/β through the origin, equally spaced along the arc."""
    q = np.array([1.2, 0.5, 0.36])
    s = np.linspace(0, 1, 41)
    pts = kin.backbone_points(q, s)
    np.testing.assert_allclose(pts[-1], kin.tip_position(q), atol=1e-15)
    radius = q[2] / q[0]
    centre = radius * np.array([math.cos(q[1]), math.sin(q[1]), 0.0])
    np.testing.assert_allclose(np.linalg.norm(pts - centre, axis=1), radius, rtol=1e-13)
    chord = 2 * radius * math.sin(q[0] * (s[1] - s[0]) / 2)
    np.testing.assert_allclose(np.linalg.norm(np.diff(pts, axis=0), axis=1), chord, rtol=1e-12)
    rots = kin.backbone_rotations(q, s)
    tangent = np.gradient(pts, s, axis=0, edge_order=2) / q[2]
    np.testing.assert_allclose(rots[:, :, 2], tangent, atol=2e-3)  # disc axis = tangent (FD)
    np.testing.assert_allclose(rots[-1], kin.tip_rotation(q), atol=1e-15)
    np.testing.assert_allclose(np.einsum("kij,kil->kjl", rots, rots), np.broadcast_to(np.eye(3), rots.shape),
                               atol=1e-14)


def test_rotation_is_product_of_elementary_rotations():
    def rz(a):
        return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])

    def ry(a):
        return np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])

    for b, g in [(0.3, 1.0), (1.5, -2.0), (2.9, 3.0)]:
        np.testing.assert_allclose(kin.tip_rotation([b, g, 0.3]), rz(g) @ ry(b) @ rz(-g), atol=1e-15)


def test_cable_lengths_equal_offset_arc_lengths():
    """Eq 4: cable j is the arc at signed distance d cos α_j inside the bend: length (R − d cos α_j) β."""
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = np.array([rng.uniform(0.1, 2.0), rng.uniform(-3, 3), rng.uniform(0.3, 0.4)])
        s = np.linspace(0, 1, 4001)
        pts = kin.backbone_points(q, s)
        rots = kin.backbone_rotations(q, s)
        for j, phi in enumerate(kin.CABLE_PHASES):
            u = np.array([math.cos(phi), math.sin(phi), 0.0])
            cable = pts + D * np.einsum("kij,j->ki", rots, u)
            length = np.sum(np.linalg.norm(np.diff(cable, axis=0), axis=1))
            assert length == pytest.approx(kin.cable_lengths(q, D)[j], rel=1e-7)
    dl = kin.actuation_displacements(q, L0, D)
    np.testing.assert_allclose(dl, L0 - kin.cable_lengths(q, D), rtol=0, atol=1e-16)


def test_actuation_matrix_is_jacobian_of_displacements():
    q = np.array([0.8, 2.2, 0.36])
    dmat = kin.actuation_matrix(q, D)
    for i in range(3):
        e = np.zeros(3)
        e[i] = 1e-6
        fd = (kin.actuation_displacements(q + e, L0, D) - kin.actuation_displacements(q - e, L0, D)) / 2e-6
        np.testing.assert_allclose(dmat[i], fd, rtol=1e-8, atol=1e-12)


@pytest.mark.parametrize("q", [q for q in _poses() if q[0] >= 0])
def test_inverse_round_trips(q):
    p, r = kin.tip_position(q), kin.tip_rotation(q)
    for qi in (kin.q_from_tip_position(p), kin.q_from_tip_pose(p, r)):
        if q[0] > 0:
            np.testing.assert_allclose(qi, q, rtol=1e-9, atol=1e-12)
        else:  # straight: γ undefined, returned as 0
            np.testing.assert_allclose(qi, [0, 0, q[2]], atol=1e-15)
        np.testing.assert_allclose(kin.tip_position(qi), p, atol=1e-15)
        np.testing.assert_allclose(kin.tip_rotation(qi), r, atol=1e-12)


def test_inverse_batch_and_hint():
    qs = np.abs(_poses())
    qs[:, 1] = np.clip(qs[:, 1], 0, 3)
    qs[qs[:, 0] == 0, 1] = 0.0  # straight: γ returned as 0
    np.testing.assert_allclose(kin.q_from_tip_position(kin.tip_position(qs)), qs, rtol=1e-9, atol=1e-12)
    qb = kin.q_from_tip_pose(kin.tip_position(qs), kin.tip_rotation(qs))
    np.testing.assert_allclose(qb, qs, rtol=1e-9, atol=1e-12)
    straight = kin.tip_position([0.0, 0.0, 0.35])
    assert kin.q_from_tip_position(straight, gamma_hint=1.25)[1] == 1.25
    q_noisy = kin.q_from_tip_position(kin.tip_position([1e-7, 2.0, 0.35]), gamma_hint=0.5, beta_tol=1e-6)
    assert q_noisy[1] == 0.5 and q_noisy[0] == pytest.approx(1e-7, rel=1e-6)
    # negative beta is the same pose as (−β, γ + π)
    np.testing.assert_allclose(kin.q_from_tip_position(kin.tip_position([-0.5, 0.2, 0.3])),
                               [0.5, 0.2 - math.pi, 0.3], rtol=1e-12)


@pytest.mark.parametrize("bad, match", [
    ([0.1, 0.2], "shape"), ([np.nan, 0, 0.3], "NaN"), ([0.1, 0.2, -0.3], "Lc"), (5.0, "shape"),
])
def test_invalid_q(bad, match):
    with pytest.raises(ValueError, match=match):
        kin.jacobian(bad)
    with pytest.raises(ValueError, match=match):
        kin.tip_position(bad)


def test_invalid_other_inputs():
    with pytest.raises(ValueError, match="pitch_radius"):
        kin.cable_lengths([0.1, 0, 0.3], -0.02)
    with pytest.raises(ValueError, match="length"):
        kin.actuation_displacements([0.1, 0, 0.3], math.nan, D)
    with pytest.raises(ValueError, match="s must be"):
        kin.backbone_points([0.1, 0, 0.3], [0.0, 1.5])
    with pytest.raises(ValueError, match="p"):
        kin.q_from_tip_position([0.0, 0.1])
    with pytest.raises(ValueError, match="NaN"):
        kin.q_from_tip_pose([0.0, 0.1, 0.3], np.full((3, 3), np.nan))
    with pytest.raises(ValueError, match="rotation"):
        kin.q_from_tip_pose([0.0, 0.1, 0.3], np.eye(2))
    with pytest.raises(ValueError, match="origin"):
        kin.q_from_tip_position([0.0, 0.0, 0.0])
