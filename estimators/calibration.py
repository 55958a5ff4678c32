"""Calibration from hanging-weight experiments: gauges, the bending-stiffness law E(β) and μ.

A lab hangs known calibration weights m on one cable at a time, loading and then unloading,
and records the settled end-disc pose (→ q by the constant-curvature inverse) and the gauge
readings. At rest the loaded cable carries exactly m·g (rope at rest) and the others carry
nothing, so the weights are the reference for the gauges, and the β-row of the estimators'
own static model, with friction at rest holding the robot short of (loading) or beyond
(unloading) the friction-free pose,

    I_p/L0 · E(β) β + C_β(q) = (D F)_β − s·f_1 D_β1,     s = +1 loading, −1 unloading   (eq 13–15, 24)

(C_β the secondary backbones' bending terms, f_1 = F (e^{μη} − 1) the capstan loss of the
loaded cable with the model's wrap angle η) is linear in E for fixed μ. Fitted here:

* gauges: reading_k = gain_k · T_k + offset_k per cable, T the known tension (least squares);
* E(β) in the paper's piecewise form (constant | linear | constant, eq 44–46; breaks chosen
  by a search over the data's β, the four moduli by linear least squares), and a smooth
  monotone alternative E = E∞ + (E0 − E∞) / (1 + (β/β_c)^p);
* μ from the loading/unloading gap (profile of the residual over μ).

Not identifiable from this data: the pitch radius d apart from E (β depends on E·I/d only),
so d stays nominal. Standard errors are the least-squares ones (σ² (AᵀA)⁻¹ with σ² from
the residuals; μ's from the curvature of its profile), conditional on the chosen breaks.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import optimize

from models import RobotParams, validation

from .analytic_model import AnalyticModel
from .modulus import CallableModulus, ModulusLaw, PiecewiseLinearModulus
from .step_fit import StepCalibration, step_from_toml, step_model, step_to_toml

__all__ = ["HangingWeightData", "GaugeCalibration", "Calibration", "calibrate_hanging_weights",
           "smooth_modulus", "load_calibration"]

G = 9.81  # m/s², the lab's g
_MAX_BREAKS = 30  # candidate break positions searched


@dataclass(frozen=True)
class HangingWeightData:
    """Settled samples of a hanging-weight calibration, one row per weight level.

    Attributes:
        cable: (N,) int, the cable carrying the weight (1..3).
        mass: (N,) kg, the calibration weight (> 0).
        loading: (N,) bool, True if the level was reached by adding weight.
        q: (N, 3) measured [β rad, γ rad, Lc m] (mocap pose → constant-curvature inverse).
        readings: (N, 3) N, gauge readings of cables 1..3 (window means).
        source: free text saying where the data came from.
    """

    cable: np.ndarray
    mass: np.ndarray
    loading: np.ndarray
    q: np.ndarray
    readings: np.ndarray
    source: str = ""

    def __post_init__(self) -> None:
        n = int(np.size(self.mass))
        cable = np.asarray(self.cable)
        if cable.shape != (n,) or not np.all(np.isin(cable, (1, 2, 3))):
            raise ValueError(f"cable must be ({n},) integers in {{1, 2, 3}}, got {self.cable!r}")
        mass = validation.array("mass", self.mass, (n,))
        if n < 3 or np.any(mass <= 0):
            raise ValueError(f"mass must hold >= 3 weights > 0 kg, got {self.mass!r}")
        object.__setattr__(self, "cable", cable.astype(int))
        object.__setattr__(self, "mass", mass)
        object.__setattr__(self, "loading", np.asarray(self.loading, dtype=bool).reshape(n))
        object.__setattr__(self, "q", validation.array("q", self.q, (n, 3)))
        object.__setattr__(self, "readings", validation.array("readings", self.readings, (n, 3)))

    @property
    def true_tensions(self) -> np.ndarray:
        """(N, 3) N: m·g on the loaded cable, 0 on the others (rest)."""
        t = np.zeros((len(self.mass), 3))
        t[np.arange(len(self.mass)), self.cable - 1] = self.mass * G
        return t


@dataclass(frozen=True)
class GaugeCalibration:
    """reading = gain · tension + offset per cable; (3,) each, offsets in N, gains 1."""

    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gain: np.ndarray = field(default_factory=lambda: np.ones(3))
    offset_se: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gain_se: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def correct(self, readings) -> np.ndarray:
        """Tensions (..., 3) N from gauge readings (..., 3) N."""
        return (np.asarray(readings, dtype=float) - self.offset) / self.gain


def _fit_gauges(data: HangingWeightData) -> GaugeCalibration:
    true = data.true_tensions
    off, gain, off_se, gain_se = np.zeros(3), np.ones(3), np.zeros(3), np.zeros(3)
    for k in range(3):
        t, r = true[:, k], data.readings[:, k]
        if np.ptp(t) > 0 and len(t) > 2:
            a = np.column_stack([t, np.ones_like(t)])
            x, *_ = np.linalg.lstsq(a, r, rcond=None)
            s2 = float(np.sum((a @ x - r) ** 2)) / (len(t) - 2)
            cov = s2 * np.linalg.inv(a.T @ a)
            gain[k], off[k] = x
            gain_se[k], off_se[k] = np.sqrt(np.diag(cov))
        else:   # never loaded: only the offset is seen, the gain stays 1 (unidentified: σ NaN)
            off[k] = float(np.mean(r))
            gain_se[k] = math.nan
            off_se[k] = float(np.std(r, ddof=1) / math.sqrt(len(r))) if len(r) > 1 else 0.0
    return GaugeCalibration(off, gain, off_se, gain_se)


def smooth_modulus(e0: float, e_inf: float, beta_c: float, power: float) -> CallableModulus:
    """E(β) = E∞ + (E0 − E∞)/(1 + (|β|/β_c)^p), Pa: monotone between E0 (β = 0) and E∞."""
    def fn(b):
        return e_inf + (e0 - e_inf) / (1.0 + (np.abs(b) / beta_c) ** power)
    return CallableModulus(fn, name="smooth")


class _Rows:
    """The β-row terms of every sample under a model with E = 1 Pa (linear in E and in f)."""

    def __init__(self, robot: RobotParams, data: HangingWeightData, routing: str) -> None:
        model = AnalyticModel(dataclasses.replace(robot, backbone_youngs_modulus=1.0,
                                                  backbone_martensite_modulus=1.0),
                              modulus="constant", friction=False, routing=routing)
        q = data.q.copy()
        q[:, 0] = np.maximum(q[:, 0], 1e-9)
        self.beta = q[:, 0]
        self.ip_beta = robot.backbone_second_moment / robot.length * self.beta   # ∂K_β/∂E
        d = model.actuation_matrix(q)                                           # (N, 3, 3)
        f = data.true_tensions
        self.rhs = np.einsum("nj,nj->n", d[:, 0, :], f) - (model.stiffness_force(q)[:, 0] - self.ip_beta)
        self.wrap = self.beta * (1.0 - 0.5 / robot.n_sections)                  # η as the model's Q_f
        self.loss = np.einsum("nj,nj->n", d[:, 0, :], f) * np.where(data.loading, 1.0, -1.0)

    def target(self, mu: float) -> np.ndarray:
        """What I_p/L0·E(β)β must equal, (N,) N·m, for friction coefficient μ."""
        return self.rhs - self.loss * np.expm1(mu * self.wrap)


def _piecewise_design(rows: _Rows, b1: float, b2: float) -> np.ndarray:
    b = rows.beta
    cols = [b < b1, (b >= b1) & (b < b2), ((b >= b1) & (b < b2)) * b, b >= b2]
    return rows.ip_beta[:, None] * np.column_stack(cols).astype(float)


def _lstsq(a: np.ndarray, y: np.ndarray):
    keep = np.any(a != 0, axis=0)
    x = np.zeros(a.shape[1])
    x[keep], *_ = np.linalg.lstsq(a[:, keep], y, rcond=None)
    return x, float(np.sum((a @ x - y) ** 2)), keep


def _breaks_candidates(beta: np.ndarray) -> list[tuple[float, float]]:
    b = np.unique(np.round(np.sort(beta), 12))
    mids = 0.5 * (b[1:] + b[:-1])
    if len(mids) > _MAX_BREAKS:                                     # a quantile grid of candidates
        mids = np.quantile(mids, np.linspace(0.0, 1.0, _MAX_BREAKS))
    mids = list(mids) + [float(b[-1]) + 1.0]                        # last: no upper piece
    out = []
    for i, b1 in enumerate(mids):
        for b2 in mids[i + 1:]:
            n_low, n_mid, n_up = np.sum(beta < b1), np.sum((beta >= b1) & (beta < b2)), np.sum(beta >= b2)
            if n_low >= 2 and n_mid >= 3 and (n_up == 0 or n_up >= 2):
                out.append((float(b1), float(b2)))
    return out


@dataclass(frozen=True)
class Calibration:
    """What the hanging-weight calibration identified (SI). Load with :func:`load_calibration`.

    Attributes:
        robot: name of the nominal preset it calibrates.
        gauges: :class:`GaugeCalibration`.
        modulus: piecewise E(β) (breaks rad, c0 Pa, c1 Pa/rad) in the paper's form.
        modulus_se: (len(c0) + len(c1),) standard errors of the fitted moduli, Pa and Pa/rad.
        smooth: (E0 Pa, E∞ Pa, β_c rad, p) of :func:`smooth_modulus`; smooth_se alike.
        friction_coefficient: μ; friction_coefficient_se.
        rms_residual: N·m, β-row residual of the piecewise fit. n_points; beta_range rad.
        source: where the data came from.
        step: optional :class:`~estimators.step_fit.StepCalibration` (step response: ωn, ζ,
            effective bending inertia and damping); None when the calibration had no step.
    """

    robot: str
    gauges: GaugeCalibration
    modulus: PiecewiseLinearModulus
    modulus_se: tuple[float, ...]
    smooth: tuple[float, float, float, float]
    smooth_se: tuple[float, float, float, float]
    friction_coefficient: float
    friction_coefficient_se: float
    rms_residual: float
    n_points: int
    beta_range: tuple[float, float]
    source: str = ""
    step: StepCalibration | None = None

    def modulus_law(self, form: str = "piecewise") -> ModulusLaw:
        """The identified E(β): form "piecewise" (the paper's) or "smooth"."""
        validation.choice("form", form, ("piecewise", "smooth"))
        return self.modulus if form == "piecewise" else smooth_modulus(*self.smooth)

    def robot_params(self, nominal: RobotParams) -> RobotParams:
        """The nominal preset with the identified μ and E(0)."""
        return dataclasses.replace(nominal, friction_coefficient=self.friction_coefficient,
                                   backbone_youngs_modulus=float(self.modulus(0.0)))

    def model(self, nominal: RobotParams, *, form: str = "piecewise", **kwargs) -> AnalyticModel:
        """:class:`AnalyticModel` of ``nominal`` with the identified E(β) and μ (kwargs pass on).

        With a step response (``step``), its body masses (backbone and cable densities, disc
        mass) are scaled so that M_ββ at the step's operating point equals the identified
        robot inertia M_eff − m_w D_j², and its bending damping is c_eff.
        """
        if nominal.name != self.robot:
            raise ValueError(f"calibration is for robot {self.robot!r}, not {nominal.name!r}")
        params, law = self.robot_params(nominal), self.modulus_law(form)
        if self.step is None:
            return AnalyticModel(params, modulus=law, **kwargs)
        return step_model(params, self.step, modulus=law, **kwargs)

    def to_toml(self) -> str:
        """The calibration as TOML text (values, standard errors, fit quality, data source)."""
        g, m = self.gauges, self.modulus
        lines = ["# continuum-twin calibration (SI units), from hanging-weight experiments",
                 f"robot = {_toml(self.robot)}", f"source = {_toml(self.source)}", "",
                 "[gauges]  # reading = gain * tension + offset, per cable 1..3"]
        lines += [f"{k} = {_toml(list(map(float, v)))}" for k, v in
                  (("offset_N", g.offset), ("offset_se_N", g.offset_se), ("gain", g.gain), ("gain_se", g.gain_se))]
        lines += ["", "[modulus]  # the paper's piecewise form: E = c0 + c1*beta on [breaks[k], breaks[k+1])",
                  f"breaks_rad = {_toml(list(m.breaks))}", f"c0_Pa = {_toml(list(m.c0))}",
                  f"c1_Pa_per_rad = {_toml(list(m.c1))}", f"se = {_toml(list(self.modulus_se))}",
                  f"rms_residual_Nm = {_toml(self.rms_residual)}", f"n_points = {self.n_points}",
                  f"beta_range_rad = {_toml(list(self.beta_range))}", "",
                  "[modulus_smooth]  # E = E_inf + (E0 - E_inf) / (1 + (beta/beta_c)^p)",
                  f"values = {_toml(list(self.smooth))}  # E0 Pa, E_inf Pa, beta_c rad, p",
                  f"se = {_toml(list(self.smooth_se))}", "",
                  "[friction]", f"mu = {_toml(self.friction_coefficient)}",
                  f"mu_se = {_toml(self.friction_coefficient_se)}", ""]
        if self.step is not None:
            lines += step_to_toml(self.step)
        return "\n".join(lines)

    def save(self, path: str | Path) -> Path:
        """Write :meth:`to_toml` to ``path`` atomically."""
        path = Path(path)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(self.to_toml(), encoding="utf-8")
        tmp.replace(path)
        return path


def _toml(v) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    return repr(float(v))


def load_calibration(path: str | Path) -> Calibration:
    """Read a calibration TOML written by :meth:`Calibration.save`; ValueError names a bad key."""
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ValueError(f"calibration file {str(path)!r} cannot be read: {exc}") from None
    try:
        g, m, s, f = doc["gauges"], doc["modulus"], doc["modulus_smooth"], doc["friction"]
        gauges = GaugeCalibration(*(validation.array(k, g[k], (3,)) for k in
                                    ("offset_N", "gain", "offset_se_N", "gain_se")))
        law = PiecewiseLinearModulus("calibrated", tuple(m["breaks_rad"]), tuple(m["c0_Pa"]),
                                     tuple(m["c1_Pa_per_rad"]))
        return Calibration(robot=str(doc["robot"]), gauges=gauges, modulus=law, modulus_se=tuple(m["se"]),
                           smooth=tuple(s["values"]), smooth_se=tuple(s["se"]),
                           friction_coefficient=validation.number("friction.mu", f["mu"], 0.0, 10.0),
                           friction_coefficient_se=float(f["mu_se"]), rms_residual=float(m["rms_residual_Nm"]),
                           n_points=int(m["n_points"]), beta_range=tuple(m["beta_range_rad"]),
                           source=str(doc.get("source", "")),
                           step=step_from_toml(doc["step_response"]) if "step_response" in doc else None)
    except KeyError as exc:
        raise ValueError(f"calibration file {str(path)!r} lacks key {exc.args[0]!r}") from None
    except (TypeError, ValueError) as exc:
        raise ValueError(f"calibration file {str(path)!r}: {exc}") from None


def _best_piecewise(rows: _Rows, mu: float):
    """(sse, (b1, b2), x, keep, a) of the best breaks for friction coefficient μ."""
    y, best = rows.target(mu), None
    for b1, b2 in _breaks_candidates(rows.beta):
        a = _piecewise_design(rows, b1, b2)
        x, sse, keep = _lstsq(a, y)
        if best is None or sse < best[0]:
            best = (sse, (b1, b2), x, keep, a)
    return best


def _fit_mu(rows: _Rows, data: HangingWeightData, nominal: float) -> tuple[float, float]:
    if not (np.any(data.loading) and np.any(~data.loading)):
        return nominal, math.nan                                  # no gap to read μ from
    res = optimize.minimize_scalar(lambda mu: _best_piecewise(rows, mu)[0], bounds=(0.0, 1.0),
                                   method="bounded", options={"xatol": 1e-7})
    mu = float(res.x)
    sse, (b1, b2), *_ = _best_piecewise(rows, mu)
    a, h = _piecewise_design(rows, b1, b2), 1e-4
    prof = [_lstsq(a, rows.target(mu + s * h))[1] for s in (-1.0, 0.0, 1.0)]
    curv = (prof[0] - 2 * prof[1] + prof[2]) / h**2               # d²SSE/dμ² = 2·Σ(∂r/∂μ)²_⊥
    s2 = sse / max(len(rows.beta) - 5, 1)
    return mu, math.sqrt(2 * s2 / curv) if curv > 0 else math.inf


def _fit_smooth(rows: _Rows, y: np.ndarray, law: PiecewiseLinearModulus):
    b = rows.beta
    # x = [E0 GPa, E∞ GPa, ln β_c, ln p]: scaled so that JᵀJ is well conditioned
    x0 = np.array([float(law(0.0)) / 1e9, float(law(b.max())) / 1e9, math.log(float(np.median(b))), math.log(2.0)])
    ip = rows.ip_beta * 1e9

    def resid(x):
        return ip * (x[1] + (x[0] - x[1]) / (1.0 + (b / math.exp(x[2])) ** math.exp(x[3]))) - y

    sol = optimize.least_squares(resid, x0, method="lm", max_nfev=4000)
    x = sol.x
    s2 = float(np.sum(sol.fun**2)) / max(len(b) - 4, 1)
    cov = s2 * np.linalg.pinv(sol.jac.T @ sol.jac)
    se = np.sqrt(np.abs(np.diag(cov)))
    vals = (float(x[0]) * 1e9, float(x[1]) * 1e9, math.exp(x[2]), math.exp(x[3]))
    return vals, (float(se[0]) * 1e9, float(se[1]) * 1e9, vals[2] * float(se[2]), vals[3] * float(se[3]))


def calibrate_hanging_weights(robot: RobotParams, data: HangingWeightData, *,
                              routing: str = "arc") -> Calibration:
    """Identify gauges, E(β) (piecewise and smooth) and μ from ``data`` (module docstring).

    ``robot`` is the nominal preset (geometry; its E and μ are not used except as μ's value
    when the data has no unloading rows); ``routing`` the estimators' cable routing.
    """
    validation.choice("routing", routing, ("arc", "chord"))
    gauges = _fit_gauges(data)
    rows = _Rows(robot, data, routing)
    if not _breaks_candidates(rows.beta):
        raise ValueError(f"calibration needs >= 7 distinct weight levels with beta > 0, got {len(rows.beta)}")
    mu, mu_se = _fit_mu(rows, data, robot.friction_coefficient)
    sse, (b1, b2), x, keep, a = _best_piecewise(rows, mu)
    n, p = len(rows.beta), int(keep.sum())
    s2 = sse / max(n - p, 1)
    se = np.full(4, math.nan)
    se[keep] = np.sqrt(np.diag(s2 * np.linalg.inv(a[:, keep].T @ a[:, keep])))
    if not keep[3]:                      # no data above b2: continue the middle piece as a constant
        b2 = float(rows.beta.max()) * (1 + 1e-9)
        x[3] = x[1] + x[2] * b2
    law = PiecewiseLinearModulus("calibrated", (0.0, b1, b2), (x[0], x[1], x[3]), (0.0, x[2], 0.0))
    y = rows.target(mu)
    smooth, smooth_se = _fit_smooth(rows, y, law)
    return Calibration(robot=robot.name, gauges=gauges, modulus=law,
                       modulus_se=(se[0], se[1], se[3], 0.0, se[2], 0.0),
                       smooth=smooth, smooth_se=smooth_se, friction_coefficient=mu,
                       friction_coefficient_se=mu_se, rms_residual=math.sqrt(sse / n), n_points=n,
                       beta_range=(float(rows.beta.min()), float(rows.beta.max())), source=data.source)
