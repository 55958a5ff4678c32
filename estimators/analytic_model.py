"""Analytic Lagrangian model of a one-segment multi-backbone continuum robot (paper §2).

q = [β, γ, Lc] (rad, rad, m), q̇ likewise per second. ONE sign convention everywhere:

    M(q) q̈ + C(q, q̇) q̇ + K(q) + Q_f = D(q) F_tot + J_epᵀ(q) Fe                  (eq 29)

K = ∇V (eq 8–11, 15), D[i, j] = ∂ΔL_j/∂q_i (eq 7, 13; eq 5 with routing="chord"),
F_tot = tensions + m_j g (the hanging weights' pull), Fe (6,) = [force N; moment N·m] the
environment applies at the end-disc centre, base frame. Quasi-statically J_epᵀ Fe = K(q) − D(q) F_tot (eq 33 with its sign fixed).

``tensions`` (3,) N ≥ 0 are the actuator tensions *in addition to* the hanging weights. A
gauge on cable j reads ``cable_tension`` = m_j (g − ΔL̈_j) + tensions_j. Gravity acts only on
the hanging weights (the paper neglects the robot's own weight, §2.3).

Every hot method takes one q (3,) or a batch (..., 3) and has ``check=False`` to skip input
validation (the estimators' fast path). The vectorised methods are the reference
implementation; one-pose evaluations, forward dynamics, the simulation and the observers
run compiled kernels (:mod:`estimators._kernels`) that read the model's constants from
:attr:`AnalyticModel.record` and are tested against the vectorised methods.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from . import _dynamics, _forcing, _kernels
from . import kinematics as kin
from ._inertia import InertiaModel
from ._routing import Routing
from ._statics import reduced_residual, solve_equilibrium
from .modulus import PiecewiseLinearModulus, modulus_law
from .parameters import ModelRecord

__all__ = ["AnalyticModel", "Trajectory"]


@dataclass(frozen=True)
class Trajectory:
    """simulate() output: t (N,) s, q (N, 3), qd (N, 3); nfev RHS calls; end_state: y (6,) at t[-1]."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    nfev: int
    end_state: np.ndarray | None = None


def _array(name, value, last: int, like: np.ndarray | None = None, nonneg: bool = False):
    a = np.asarray(value, dtype=float)
    if a.ndim == 0 or a.shape[-1] != last:
        raise ValueError(f"{name} must have shape ({last},) or (..., {last}), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} = {a} contains NaN or inf; allowed: finite values")
    if nonneg and np.any(a < 0):
        raise ValueError(f"{name} = {a} is out of range: cable tensions must be >= 0 N")
    if like is not None and a.ndim > 1 and a.shape[:-1] != like.shape[:-1]:
        raise ValueError(f"{name} batch shape {a.shape[:-1]} does not match q {like.shape[:-1]}")
    return a


def _sum3(x):
    """Σ over the last axis of length 3 as np.sum does it ((x0 + x1) + x2), minus its overhead."""
    return x[..., 0] + x[..., 1] + x[..., 2]


def _mv(a, x):
    return np.einsum("...ij,...j->...i", a, x)


class AnalyticModel:
    """Constant-curvature Lagrangian model (numpy/scipy only).

    Args:
        params: :class:`models.RobotParams`.
        modulus: E(β) law of the backbone bending: "constant", "eq44", "eq45", "eq46", a
            callable E(β) → Pa, or a :class:`~estimators.modulus.ModulusLaw` (secant reading).
        include_disc_mass: add the n moving discs (thin discs at σ = i/n) to T.
        include_cable_mass: cables' translational, rotational and drive energy (eq 16, 20, 21).
        hanging_masses: (3,) kg, weights hanging on cables 1..3 (inertia ½ m_j ΔL̇_j² in T,
            weight m_j g as tension).
        gravity: g, m/s², for the hanging weights.
        friction: include Q_f with μ = params.friction_coefficient (False: μ = 0).
        friction_velocity: v_s, m/s, of the smoothed sign tanh(ΔL̇_j / v_s).
        routing: cable path for ΔL and D everywhere (tension work, statics, friction, drive
            and weight inertia, gauge reading): "arc" (eq 7, ΔL_j = L0 − Lc + dβ cos α_j) or
            "chord" (eq 5, straight segments between the n + 1 discs). The secondary
            backbones' bending energy keeps eq 4's L_j either way (docs/model.md).
        bending_damping: c_β, N·m·s/rad: Q_d = c_β (β̇, β² γ̇, 0) in the dynamics, not in the observers.
    Both include_disc_mass=False and hanging_masses=0 (and routing="arc") reproduce the paper's model.
    """

    def __init__(self, params, *, modulus="constant", include_disc_mass: bool = False,
                 include_cable_mass: bool = True, hanging_masses=(0.0, 0.0, 0.0),
                 gravity: float = 9.81, friction: bool = True, friction_velocity: float = 1e-3,
                 routing: str = "arc", bending_damping: float = 0.0):
        self.params = p = params
        self._routing = Routing(routing, length=p.length, pitch_radius=p.pitch_radius, n_sections=p.n_sections)
        self.routing = routing
        self.modulus = modulus_law(modulus, youngs_modulus=p.backbone_youngs_modulus,
                                   martensite_modulus=p.backbone_martensite_modulus)
        hm = np.asarray(hanging_masses, dtype=float)
        if hm.shape != (3,) or not np.all(np.isfinite(hm)) or np.any(hm < 0):
            raise ValueError(f"hanging_masses = {hanging_masses!r} is out of range: need 3 finite masses >= 0 kg")
        for name, v, lo in (("gravity", gravity, 0.0), ("friction_velocity", friction_velocity, 1e-300),
                            ("bending_damping", bending_damping, 0.0)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= lo):
                raise ValueError(f"{name} = {v!r} is out of range: must be finite and >= {lo}")
        self.hanging_masses, self.gravity = hm, float(gravity)
        self.include_disc_mass, self.include_cable_mass = bool(include_disc_mass), bool(include_cable_mass)
        self.friction_coefficient = p.friction_coefficient if friction else 0.0
        self.friction_velocity, self.bending_damping = float(friction_velocity), float(bending_damping)
        self._weights = hm * self.gravity  # N, m_j g
        self._weight_list = tuple(self._weights.tolist())
        ms = p.cable_mass if include_cable_mass else 0.0
        self._inertia = InertiaModel(
            backbone_mass=p.backbone_mass, backbone_diameter=p.backbone_diameter, cable_mass=ms,
            cable_diameter=p.cable_diameter, pitch_radius=p.pitch_radius, drive_masses=ms + hm,
            disc_mass=p.disc_mass if include_disc_mass else 0.0, disc_radius=p.disc_radius,
            disc_thickness=p.disc_thickness, n_sections=p.n_sections, routing=self._routing)
        self._l0, self._d = p.length, p.pitch_radius
        self._ip_l0 = p.backbone_second_moment / p.length                      # I_p / L0
        self._esis = p.cable_youngs_modulus * p.cable_second_moment             # Es I_s
        self._ka = p.backbone_youngs_modulus * p.backbone_area / p.length        # E A_p / L0
        self._record: ModelRecord | None = None

    @property
    def record(self) -> ModelRecord:
        """The constants as a :class:`~estimators.parameters.ModelRecord` (``.packed``: the kernels'
        input); ValueError for a callable modulus law."""
        if self._record is None:
            self._record = ModelRecord.build(self.params, self.modulus, self._inertia, chord=self.routing == "chord",
                                             friction_coefficient=self.friction_coefficient, weights=self._weight_list,
                                             friction_velocity=self.friction_velocity,
                                             bending_damping=self.bending_damping)
        return self._record

    # ---- kinematics (eq 1–7), delegated --------------------------------------------------
    def tip_position(self, q):
        """Eq 1: (..., 3) m."""
        return kin.tip_position(q)

    def tip_rotation(self, q):
        """(..., 3, 3) end-disc orientation, columns = disc axes."""
        return kin.tip_rotation(q)

    def jacobian(self, q, *, check: bool = True):
        """Eq 2–3: J_ep (..., 6, 3), [Ṗ; ω] = J_ep q̇ (base frame)."""
        return kin.jacobian(q) if check else self._jacobian(q)

    def backbone_points(self, q, s):
        return kin.backbone_points(q, s)

    def cable_lengths(self, q):
        """Routed cable lengths (..., 3) m: eq 4 (arc) or eq 5 (chord)."""
        return self._routing.lengths(q)

    def actuation_displacements(self, q):
        """ΔL = L0 − L_j (..., 3) m: eq 7 (arc) or its chord form (eq 5)."""
        return self._routing.displacements(q)

    def q_from_tip_position(self, position, **kwargs):
        return kin.q_from_tip_position(position, **kwargs)

    def q_from_tip_pose(self, position, rotation=None, **kwargs):
        """q from (position, rotation); rotation None → from the position only (as the paper)."""
        if rotation is None:
            return kin.q_from_tip_position(position, **kwargs)
        return kin.q_from_tip_pose(position, rotation, **kwargs)

    def _jacobian(self, q):
        q = np.asarray(q, dtype=float)
        return kin._jacobian_scalar(*q.tolist()) if q.shape == (3,) else kin.jacobian(q)

    # ---- statics (eq 8–15, 30) -------------------------------------------------------------
    def potential_energy(self, q):
        """Eq 8–11: V (...,) J = I_p W(β)/L0 + Σ_j Es I_s β²/(2 L_j) + E A_p (Lc − L0)²/(2 L0)."""
        q = kin.as_q(q)
        b, lj = q[..., 0], kin.cable_lengths(q, self._d)
        return (self._ip_l0 * self.modulus.work(b) + np.sum(self._esis * b[..., None] ** 2 / (2 * lj), axis=-1)
                + 0.5 * self._ka * (q[..., 2] - self._l0) ** 2)

    def stiffness_force(self, q, *, check: bool = True):
        """Eq 15 corrected: K = ∇V (..., 3) [N·m/rad, N·m/rad, N].

        K_β = I_p E(β) β/L0 + Σ Es I_s [β/L_j + d β² cos α_j/(2L_j²)]
        K_γ = −Σ Es I_s d β³ sin α_j/(2 L_j²)
        K_L = −Σ Es I_s β²/(2 L_j²) + E A_p (Lc − L0)/L0      (A_p, not A_s: discrepancy 4)
        """
        return self._stiffness(kin.as_q(q) if check else q)

    def _stiffness(self, q):
        q = np.asarray(q, dtype=float)
        if q.shape == (3,) and isinstance(self.modulus, PiecewiseLinearModulus):
            return np.array(_kernels.stiffness(self.record.packed, q[0], q[2], _kernels.cable_trig(q[1])))
        if q.shape == (3,):
            return self._stiffness(q[None])[0]
        b, lc = q[..., 0], q[..., 2]
        a = kin.cable_angles(q[..., 1])
        ca, sa = np.cos(a), np.sin(a)
        lj = lc[..., None] - self._d * b[..., None] * ca
        t = self._esis * b[..., None] ** 2 / (2 * lj * lj)
        out = np.empty(q.shape)
        out[..., 0] = self._ip_l0 * self.modulus.moment_factor(b) + _sum3(
            self._esis * b[..., None] / lj + t * self._d * ca)
        out[..., 1] = -_sum3(t * self._d * b[..., None] * sa)
        out[..., 2] = -_sum3(t) + self._ka * (lc - self._l0)
        return out

    def actuation_matrix(self, q, *, check: bool = True):
        """D (..., 3, 3), D[i, j] = ∂ΔL_j/∂q_i of the routing (eq 13, row 2 sign fixed: discrepancy 3)."""
        return self._actuation(kin.as_q(q) if check else q)

    def _actuation(self, q):
        return self._routing.matrix(q)

    def total_tensions(self, tensions):
        """F_tot = tensions + m_j g, (..., 3) N: what pulls the cables at rest."""
        t = np.asarray(tensions, dtype=float)
        if t.ndim != 2 or t.shape[0] < 64 or t.shape[1] != 3:
            return t + self._weights
        # a long (S, 3) series (the RK4's stage times): the same sums without a 3-wide broadcast loop
        w = self._weights
        if t.flags.c_contiguous and w[0] == w[1] == w[2] and not np.signbit(w).any():
            return t + w[0]        # equal weights (none: the estimators' model)
        out = np.empty(t.shape)   # column by column
        for j in range(3):
            np.add(t[:, j], self._weights[j], out=out[:, j])
        return out

    def static_tensions(self, q, wrench=None):
        """Eq 30: actuator tensions (..., 3) N holding q under wrench Fe (..., 6), at rest.

        Unique at every pose (D with its γ-row divided by β is invertible, also at β = 0).
        Negative entries mean that cable would have to push. Hanging weights are subtracted
        (the result is what the actuators add). Friction (set-valued at rest) is ignored.
        """
        q = kin.as_q(q)
        w = None if wrench is None else _array("wrench", wrench, 6, q)
        rt = reduced_residual(self, q, np.zeros(q.shape), w)
        return self._routing.tensions(rt, q) - self._weights

    def solve_static(self, tensions, wrench=None, q0=None):
        """q (3,) in equilibrium under actuator tensions (3,) N ≥ 0 and wrench Fe (6,), at rest.

        q0: start of the search (continuation along a load path); default: the linear
        solution. Returns β ≥ 0, γ ∈ (−π, π] (γ = 0 if β = 0). :class:`estimators.errors.NoEquilibrium`
        (a RuntimeError) if none is found or it lies outside Lc > 0, β ≤ π.
        """
        f = _array("tensions", tensions, 3, nonneg=True)
        if f.shape != (3,):
            raise ValueError(f"tensions must have shape (3,) for solve_static, got {f.shape}")
        w = None if wrench is None else _array("wrench", wrench, 6)
        if w is not None and w.shape != (6,):
            raise ValueError(f"wrench must have shape (6,) for solve_static, got {w.shape}")
        q0 = None if q0 is None else kin.as_q(q0, "q0")
        return solve_equilibrium(self, f + self._weights, w, q0)

    # ---- dynamics (eq 16–29) ---------------------------------------------------------------
    def mass_matrix(self, q, *, check: bool = True):
        """M(q) (..., 3, 3) kg·[m², m², 1]: T = ½ q̇ᵀ M q̇ from eq 16 + 20 + 21 (+ discs, weights)."""
        q = kin.as_q(q) if check else np.asarray(q, dtype=float)
        b, g, lc = self._split(q)
        return self._inertia.mass_matrix(b, g, lc)

    def mass_matrix_derivative(self, q, *, check: bool = True):
        """(M, dM) with dM (..., 3, 3, 3), dM[..., k, i, j] = ∂M_ij/∂q_k."""
        q = kin.as_q(q) if check else np.asarray(q, dtype=float)
        return self._inertia.mass_and_derivative(*self._split(q))

    @staticmethod
    def _split(q):
        if q.shape == (3,):
            return tuple(q.tolist())
        return q[..., 0], q[..., 1], q[..., 2]

    def _q_qd(self, q, qd, check):
        if not check:
            return np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        q = kin.as_q(q)
        qd = _array("qd", qd, 3)
        if qd.shape != q.shape:
            raise ValueError(f"qd shape {qd.shape} must equal q shape {q.shape}")
        return q, qd

    def kinetic_energy(self, q, qd, *, check: bool = True):
        """T = ½ q̇ᵀ M q̇ (...,) J."""
        q, qd = self._q_qd(q, qd, check)
        return 0.5 * np.einsum("...i,...i->...", qd, _mv(self.mass_matrix(q, check=False), qd))

    def generalized_momentum(self, q, qd, *, check: bool = True):
        """p = M q̇ (eq 34), (..., 3)."""
        q, qd = self._q_qd(q, qd, check)
        return _mv(self.mass_matrix(q, check=False), qd)

    def coriolis_matrix(self, q, qd, *, check: bool = True):
        """C (..., 3, 3) from the Christoffel symbols of M.

        C_ij = ½ Σ_k (∂_k M_ij + ∂_j M_ik − ∂_i M_jk) q̇_k.
        Ṁ − 2C is skew-symmetric and Ṁ = C + Cᵀ.
        """
        q, qd = self._q_qd(q, qd, check)
        _, dm = self.mass_matrix_derivative(q, check=False)
        mdot = np.einsum("...kij,...k->...ij", dm, qd)
        x = np.einsum("...jik,...k->...ij", dm, qd)  # X_ij = Σ_k ∂_j M_ik q̇_k
        return 0.5 * (mdot + x - np.swapaxes(x, -1, -2))

    def momentum_rate_terms(self, q, qd, *, check: bool = True):
        """Cᵀ q̇ = ½ q̇ᵀ (∂M/∂q_i) q̇, (..., 3): the EFOGM drift term (discrepancy 5)."""
        q, qd = self._q_qd(q, qd, check)
        bd, gd, ld = self._split(qd)
        r = self._inertia.rate_terms(*self._split(q), bd, gd, ld)
        return np.array(r, dtype=float) if q.shape == (3,) else np.stack(r, axis=-1)

    def momentum_terms(self, q, qd, *, check: bool = True):
        """(p, Cᵀq̇), each (..., 3): p = M q̇ (eq 34) and ½ q̇ᵀ (∂M/∂q_i) q̇ (discrepancy 5),
        from one evaluation of M's entries (what EFOGM needs per sample)."""
        q, qd = self._q_qd(q, qd, check)
        p, r = self._inertia.momentum_and_rate(*self._split(q), *self._split(qd))
        if q.shape == (3,):
            return np.array(p, dtype=float), np.array(r, dtype=float)
        return np.stack(p, axis=-1), np.stack(r, axis=-1)

    def friction_force(self, q, qd, tensions, *, check: bool = True):
        """Q_f (..., 3): cable–hole friction, eq 24–27 in a dimensionally consistent form.

        Each cable loses f_j = F_tot,j (e^{μη} − 1) (capstan, eq 24) opposing its sliding
        ΔL̇_j = D_jᵀ q̇, mapped by virtual work: Q_f = Σ_j f_j tanh(ΔL̇_j / v_s) D_j, so
        Q_fᵀ q̇ ≥ 0. Wrap angle η = |β| (1 − 1/(2n)): the turn at the base hole (β/2n) plus
        n − 1 interior holes (β/n each) of the straight-section cable path.
        """
        if check:
            q, qd = self._q_qd(q, qd, True)
            tensions = _array("tensions", tensions, 3, q, nonneg=True)
        if self.friction_coefficient == 0.0:
            return np.zeros(np.shape(q))
        q = np.asarray(q, dtype=float)
        one = q.shape == (3,) and np.shape(qd) == (3,) and np.shape(tensions) == (3,)
        if one and isinstance(self.modulus, PiecewiseLinearModulus):
            par = self.record.packed
            dmat = _kernels.actuation(par, q[0], q[2], _kernels.cable_trig(q[1]))
            return np.array(_kernels.friction(par, q[0], np.asarray(qd, dtype=float), self.total_tensions(tensions),
                                              dmat))
        return _dynamics.friction(self, q, qd, self.total_tensions(tensions), self._actuation(q))

    def forward_dynamics(self, q, qd, tensions, wrench=None, *, check: bool = True):
        """Eq 29 solved for q̈ (..., 3): M q̈ = D F_tot + J_epᵀ Fe − C q̇ − K − Q_f − Q_d.

        Solved in the scaled form of :mod:`estimators._dynamics` (regular as β → 0); at
        β = 0 exactly γ̈ = 0 (γ is no coordinate there).
        """
        if check:
            q, qd = self._q_qd(q, qd, True)
            tensions = _array("tensions", tensions, 3, q, nonneg=True)
            wrench = None if wrench is None else _array("wrench", wrench, 6, q)
        return _dynamics.forward(self.record.packed, q, qd, self.total_tensions(tensions), wrench)

    def cable_tension(self, q, qd, qdd, tensions):
        """Gauge reading of each cable, (..., 3) N: m_j (g − ΔL̈_j) + tensions_j.

        ΔL̈_j = D_jᵀ q̈ + q̇ᵀ (∂D_j/∂q) q̇ (arc, ∂²ΔL_j: β–γ: −d sin α_j, γ–γ: −d β cos α_j;
        chord: :meth:`~estimators._routing.Routing.velocity_terms`).
        """
        q, qd = self._q_qd(q, qd, True)
        qdd = _array("qdd", qdd, 3, q)
        tensions = _array("tensions", tensions, 3, q, nonneg=True)
        a = kin.cable_angles(q[..., 1])
        dd = np.einsum("...ij,...i->...j", self._actuation(q), qdd) + self._routing.velocity_terms(
            q[..., 0], q[..., 2], np.cos(a), np.sin(a), qd[..., 0], qd[..., 1], qd[..., 2])
        return self.hanging_masses * (self.gravity - dd) + tensions

    def total_energy(self, q, qd, tensions):
        """T + V − F_tot·ΔL (...,) J: conserved for constant tensions, no wrench, no friction."""
        work = np.sum(self.total_tensions(tensions) * self.actuation_displacements(q), axis=-1)
        return self.kinetic_energy(q, qd) + self.potential_energy(q) - work

    def simulate(self, t_eval, q0, qd0, tensions, wrench=None, *, rtol: float = 1e-8,
                 atol: float = 1e-11, method: str = "DOP853", step: float | None = None,
                 vectorized: bool = False, start_state=None) -> Trajectory:
        """Integrate eq 29 from t_eval[0] to t_eval[-1]; the states at t_eval.

        tensions: (3,) N or a callable t → (3,). wrench: None, (6,) or a callable t → (6,).
        vectorized: the callables take times (S,) and return (S, 3) / (S, 6).
        method: a scipy.integrate.solve_ivp method ("DOP853", "LSODA", ...; adaptive, with
        rtol and ``atol`` (a float or (6,)) on y = [β, γ, Lc − L0, β̇, γ̇, L̇c], Lc shifted so
        rtol acts on the compression) or "RK4": classical Runge–Kutta with fixed steps of at
        most ``step`` s (each t_eval interval split evenly), fully compiled, its cost set by
        the step count alone. RK4 is stable for step · ω_max < 2.8 (ω_max the fastest mode,
        rad/s, or friction's rate v ↦ Q_f/M near zero sliding speed); its error is O(step⁴).
        RuntimeError if the solver fails or RK4 diverges. start_state: an earlier ``end_state``
        to continue from instead of q0, qd0 (exactly: they would round Lc − L0).
        """
        t_eval = np.asarray(t_eval, dtype=float)
        if t_eval.ndim != 1 or len(t_eval) < 2 or np.any(np.diff(t_eval) <= 0):
            raise ValueError("t_eval must be a 1-D increasing array of >= 2 times (s)")
        q0 = kin.as_q(q0, "q0")
        qd0 = _array("qd0", qd0, 3)
        if method == "RK4" and not (isinstance(step, (int, float)) and math.isfinite(step) and step > 0):
            raise ValueError(f"step = {step!r} is out of range: method 'RK4' needs a finite step > 0 s")
        f_of = _forcing.forcing(tensions, 3, "tensions", vectorized, lambda v: _array("tensions", v, 3, nonneg=True))
        w_of = _forcing.forcing(wrench, 6, "wrench", vectorized, lambda v: _array("wrench", v, 6))
        f0 = f_of(t_eval[:1])[0] if vectorized else f_of(t_eval[0])
        _array("tensions(t0)", f0, 3, nonneg=True)
        if method == "RK4":
            t, q, qd, nfev, end = _dynamics.integrate_rk4(self, t_eval, q0, qd0, *_forcing.stacked(
                f_of, w_of, vectorized), step=float(step), start_state=start_state)
        else:
            t, q, qd, nfev, end = _dynamics.integrate(self, t_eval, q0, qd0, *_forcing.single(f_of, w_of, vectorized),
                                                      rtol=rtol, atol=atol, method=method, start_state=start_state)
        return Trajectory(t=t, q=q, qd=qd, nfev=nfev, end_state=end)

