"""calibrate: the lab's hanging-weight calibration, run on the twin, written as a calibration TOML.

Known weights (default 100–1500 g in 100 g steps) are hung on each cable in turn, loading and
then unloading in reverse, without resetting the robot in between (friction and material memory
carry over, as on a bench). At every level the twin settles and its lab is averaged over a
window: the constant-curvature inverse of each mocap pose gives q, the gauges give readings.
:func:`estimators.calibration.calibrate_hanging_weights` then identifies the gauges' offsets and
gains, E(β) in the paper's piecewise form and a smooth form, and μ (docs/calibration.md).
Then (config key ``step_response``, default on) the step response: a weight (500 g) on one
cable, settled, then a step of that cable's tension; the mocap bend (q from the tip position)
is fitted by :func:`estimators.step_fit.fit_step_response` for ωn, ζ and G(0) (eq 42–43 form),
giving the effective bending inertia and damping the calibrated analytic model uses.

Written: ``calibration.toml`` (load it with ``--calibration FILE`` or
``estimators.calibration.load_calibration``), the per-level data and the identified parameters
beside the twin's true ones: by default the twin is an as-built robot (config key ``as_built``,
``models.as_built``), so "true" is the as-built robot's E and its lab's gauge offsets and gains,
all recorded in the summary under "as_built"; the fit itself sees only the nominal preset.
"""

from __future__ import annotations

import dataclasses
import sys
from dataclasses import dataclass, field

import numpy as np

from estimators.analytic_model import AnalyticModel
from estimators.calibration import Calibration, HangingWeightData, calibrate_hanging_weights
from estimators.kinematics import q_from_tip_pose, q_from_tip_position
from estimators.step_fit import StepCalibration, effective_dynamics, fft_peak_omega, fit_step_response
from scenarios.cli.common import entry_points, script_main
from scenarios.experiments.materials import twin_material as _twin_material
from scenarios.io.config import config_to_dict
from scenarios.io.results import ScenarioResult, format_text_table
from twin import Twin

__all__ = ["COMMAND", "CONFIG", "CalibrateConfig", "DEFAULT_ROBOTS", "collect", "identify", "run", "format_table",
           "add_arguments", "main"]

COMMAND = "calibrate"  # the ctwin sub-command (scenarios.cli.registry)
DEFAULT_ROBOTS = ("paper-7disc",)
CALIBRATION_FILE = "calibration.toml"


@dataclass(frozen=True)
class CalibrateConfig:
    weights_g: tuple[float, ...] = field(default=tuple(float(w) for w in range(100, 1501, 100)),
                                         metadata={"range": (1.0, 5000.0), "unit": "g",
                                                   "help": "calibration weights, loading order"})
    cables: tuple[int, ...] = field(default=(1, 2, 3), metadata={"range": (1, 3), "help": "cables, in turn"})
    unload: bool = field(default=True, metadata={"help": "take the weights off again (gives mu)"})
    material: str = field(default="auto", metadata={
        "choices": ("linear", "niti", "eq44", "eq45", "eq46", "auto"), "help": "twin NiTi law (auto: as x-push)"})
    friction: bool = field(default=True, metadata={"help": "twin cable-disc friction"})
    as_built: int = field(default=0, metadata={"range": (-1, 2**31 - 1),
                                               "help": "seed of the as-built twin robot (-1: as drawn)"})
    routing: str = field(default="arc", metadata={"choices": ("arc", "chord"),
                                                  "help": "the estimators' cable routing the fit uses"})
    measure_s: float = field(default=0.5, metadata={"range": (0.01, 60.0), "unit": "s",
                                                    "help": "averaging window per level"})
    mocap_rate: float = field(default=120.0, metadata={"range": (1.0, 500.0), "unit": "Hz"})
    mocap_position_noise: float = field(default=0.2e-3, metadata={"range": (0.0, 0.01), "unit": "m"})
    mocap_orientation_noise: float = field(default=5e-3, metadata={"range": (0.0, 0.5), "unit": "rad"})
    tension_noise: float = field(default=0.01, metadata={"range": (0.0, 10.0), "unit": "N"})
    settle_tol: float = field(default=1e-7, metadata={"range": (1e-12, 1e-2), "unit": "m/s"})
    settle_max_s: float = field(default=30.0, metadata={"range": (0.1, 1000.0), "unit": "s"})
    step_response: bool = field(default=True, metadata={"help": "also run the step response (omega_n, zeta, "
                                                                "effective inertia and damping)"})
    step_weight_g: float = field(default=500.0, metadata={"range": (0.0, 5000.0), "unit": "g",
                                                          "help": "step response: weight on step_cable"})
    step_cable: int = field(default=1, metadata={"range": (1, 3), "help": "step response: stepped cable"})
    step_N: float = field(default=2.0, metadata={"range": (0.05, 50.0), "unit": "N",
                                                 "help": "step response: extra tension of step_cable"})
    step_baseline_s: float = field(default=0.5, metadata={"range": (0.05, 60.0), "unit": "s",
                                                          "help": "step response: bend averaged before the step"})
    step_duration_s: float = field(default=3.0, metadata={"range": (0.2, 600.0), "unit": "s",
                                                          "help": "step response: fitted time after the step"})

    def __post_init__(self) -> None:
        if len(set(self.weights_g)) < 7:
            raise ValueError(f"config key 'weights_g' needs >= 7 distinct weights, got {list(self.weights_g)}")
        if not self.cables or len(set(self.cables)) != len(self.cables):
            raise ValueError(f"config key 'cables' must name distinct cables, got {list(self.cables)}")
        if self.measure_s * self.mocap_rate < 1:
            raise ValueError("config keys 'measure_s' and 'mocap_rate' give no sample per level")


CONFIG = CalibrateConfig


def collect(twin, config: CalibrateConfig, progress=None) -> HangingWeightData:
    """Run the protocol on ``twin``; one row per (cable, level), window means."""
    progress = progress or (lambda *_: None)
    weights = [w / 1000.0 for w in config.weights_g]
    seq = [(w, True) for w in weights] + ([(w, False) for w in weights[-2::-1]] if config.unload else [])
    rows, total = [], len(config.cables) * len(seq)
    for ci, cable in enumerate(config.cables):
        for k, (w, loading) in enumerate(seq):
            masses = np.zeros(3)
            masses[cable - 1] = w
            twin.set_hanging_masses(masses)
            twin.settle(tol=config.settle_tol, max_time=config.settle_max_s)
            samples = twin.run(config.measure_s)
            q = np.array([q_from_tip_pose(s.tip_position, s.tip_rotation) for s in samples])
            rows.append((cable, w, loading, q.mean(axis=0), np.mean([s.tensions for s in samples], axis=0)))
            progress((ci * len(seq) + k + 1) / total, f"cable {cable}: {w * 1e3:g} g")
        twin.set_hanging_masses(np.zeros(3))
        twin.settle(tol=config.settle_tol, max_time=config.settle_max_s)
    c, m, ld, q, r = zip(*rows)
    return HangingWeightData(np.array(c), np.array(m), np.array(ld), np.array(q), np.array(r),
                             source=f"twin hanging weights, cables {list(config.cables)}, {len(seq)} levels each")


def _planar(q: np.ndarray, cable: int) -> np.ndarray:
    """Bend (rad) in cable ``cable``'s plane, β cos(γ − φ_j), of q (..., 3)."""
    return q[..., 0] * np.cos(q[..., 1] - 2 * np.pi * (cable - 1) / 3)


def step_response(twin, config: CalibrateConfig, robot) -> tuple[StepCalibration, dict]:
    """The step protocol on ``twin``: (StepCalibration of the mocap bend, the twin's truth
    {"omega_n_fit_rad_s": fit of the true bend, "omega_n_fft_rad_s": its FFT peak})."""
    j = config.step_cable - 1
    masses = np.zeros(3)
    masses[j] = config.step_weight_g / 1000.0
    twin.set_hanging_masses(masses)
    twin.settle(tol=config.settle_tol, max_time=config.settle_max_s)
    base = twin.run(config.step_baseline_s)
    q_base = np.array([q_from_tip_position(s.tip_position) for s in base])
    extra = np.zeros(3)
    extra[j] = config.step_N
    t0 = twin.time
    twin.set_tensions(extra)
    samples = twin.run(config.step_duration_s)
    twin.set_tensions(np.zeros(3))
    twin.set_hanging_masses(np.zeros(3))
    t = np.array([s.time for s in samples])
    y = _planar(np.array([q_from_tip_position(s.tip_position) for s in samples]), config.step_cable)
    y_base = _planar(q_base, config.step_cable)
    fit = fit_step_response(t, y, t0=t0, y0=float(np.mean(y_base)), delta_f=config.step_N,
                            y0_se=float(np.std(y_base, ddof=1) / np.sqrt(len(y_base))))
    model = AnalyticModel(robot, routing=config.routing)
    step = effective_dynamics(model, fit, cable=config.step_cable, weight_kg=masses[j], step_n=config.step_N,
                              q_eq=q_base.mean(axis=0), source=f"twin step response, {config.step_N:g} N on cable "
                              f"{config.step_cable} under {config.step_weight_g:g} g, q from mocap position")
    y_true = _planar(np.array([s.truth.q for s in samples]), config.step_cable)
    truth = {"omega_n_fit_rad_s": fit_step_response(t, y_true, t0=t0, y0=0.0, delta_f=config.step_N).omega_n,
             "omega_n_fft_rad_s": fft_peak_omega(t, y_true),
             "nominal_inertia_kg_m2": float(model.mass_matrix(np.asarray(step.q_eq))[0, 0])}
    return step, truth


def _step_rows(step: StepCalibration, truth: dict) -> list[list]:
    return [["omega_n (rad/s)", step.omega_n, step.omega_n_se, truth["omega_n_fit_rad_s"]],
            ["zeta", step.zeta, step.zeta_se, None],
            ["G(0) (rad/N)", step.dc_gain, step.dc_gain_se, None],
            ["M_eff setup (kg m2)", step.inertia, step.inertia_se, None],
            ["M robot (kg m2)", step.robot_inertia, step.inertia_se, None],
            ["c_eff (N m s/rad)", step.damping, step.damping_se, None]]


def _parameters(cal: Calibration, built) -> tuple[list[str], list[list]]:
    """Identified vs the twin's true values (``built``: the twin's AsBuiltRobot, robot and lab)."""
    g, law, robot = cal.gauges, cal.modulus, built.params
    rows = [["E(0) (Pa)", float(law(0.0)), cal.modulus_se[0], robot.backbone_youngs_modulus],
            ["mu", cal.friction_coefficient, cal.friction_coefficient_se, robot.friction_coefficient]]
    for k in range(3):
        rows += [[f"gauge {k + 1} offset (N)", float(g.offset[k]), float(g.offset_se[k]),
                  float(built.gauge_offset[k])],
                 [f"gauge {k + 1} gain", float(g.gain[k]), float(g.gain_se[k]), float(built.gauge_gain[k])]]
    rows += [[f"E break {i} (rad)", b, None, None] for i, b in enumerate(law.breaks[1:], 1)]
    # an unidentified value has a NaN standard error: "n/a" in the table, null in JSON
    rows = [[v if not isinstance(v, float) or np.isfinite(v) else None for v in r] for r in rows]
    return ["parameter", "calibrated", "std_error", "true"], rows


def _identify(config: CalibrateConfig, *, robot, seed: int, progress):
    """:func:`identify`, plus the step response's twin truth ({} without it)."""
    progress = progress or (lambda *_: None)
    material = _twin_material(config.material, robot)
    twin = Twin.from_robot(robot, as_built=None if config.as_built < 0 else config.as_built,
                           material=material, friction=config.friction, mocap_rate=config.mocap_rate,
                           mocap_position_noise=config.mocap_position_noise,
                           mocap_orientation_noise=config.mocap_orientation_noise,
                           tension_noise=config.tension_noise, seed=seed)
    data = collect(twin, config, progress)
    cal, truth = calibrate_hanging_weights(robot, data, routing=config.routing), {}
    if config.step_response:
        progress(1.0, "step response")
        step, truth = step_response(twin, config, robot)
        cal = dataclasses.replace(cal, step=step)
    return material, data, cal, twin.as_built, truth


def identify(config: CalibrateConfig, *, robot, seed: int = 0, progress=None):
    """The protocol on a fresh twin of ``robot``: (twin material, HangingWeightData, Calibration
    (with its step response unless ``step_response = false``), the twin's AsBuiltRobot)."""
    return _identify(config, robot=robot, seed=seed, progress=progress)[:4]


def run(config: CalibrateConfig, *, robot, seed: int = 0, progress=None) -> ScenarioResult:
    """The calibration experiment on one robot (module doc)."""
    material, data, cal, as_built, step_truth = _identify(config, robot=robot, seed=seed, progress=progress)
    level = np.arange(len(data.mass), dtype=float)
    series = {f"level/{name}": v for name, v in (
        ("cable", data.cable.astype(float)), ("mass_kg", data.mass), ("beta_rad", data.q[:, 0]),
        ("gamma_rad", data.q[:, 1]), ("Lc_m", data.q[:, 2]), ("reading1_N", data.readings[:, 0]),
        ("reading2_N", data.readings[:, 1]), ("reading3_N", data.readings[:, 2]))}
    header, rows = _parameters(cal, as_built)
    if cal.step is not None:
        rows += _step_rows(cal.step, step_truth)
    summary = {"robot": robot.name, "twin_material": material, "routing": config.routing,
               "n_levels": len(data.mass), "beta_range_rad": list(cal.beta_range),
               "rms_residual_Nm": cal.rms_residual, "friction_coefficient": cal.friction_coefficient,
               "modulus": {"breaks_rad": list(cal.modulus.breaks), "c0_Pa": list(cal.modulus.c0),
                           "c1_Pa_per_rad": list(cal.modulus.c1)},
               "smooth_modulus": list(cal.smooth), "calibration_file": CALIBRATION_FILE,
               "as_built": as_built.to_dict(),
               "step_response": None if cal.step is None else {**dataclasses.asdict(cal.step), "twin": step_truth}}
    return ScenarioResult(name=COMMAND, config={"scenario": config_to_dict(config), "robot": robot.name,
                                                "seed": seed},
                          time=level, series=series, summary=summary, tables={"parameters": (header, rows)},
                          attachments={CALIBRATION_FILE: cal.to_toml()})


def format_table(result: ScenarioResult) -> str:
    header, rows = result.tables["parameters"]
    s = result.summary
    title = (f"calibrate — {s['robot']}, twin {s['twin_material']}, {s['n_levels']} levels, "
             f"β {s['beta_range_rad'][0]:.3f}–{s['beta_range_rad'][1]:.3f} rad")
    notes = [f"fit RMS residual {s['rms_residual_Nm']:.3g} N·m (β row); written to {s['calibration_file']} "
             "with --out", "E(0) is the estimators' model's E at β = 0; true: the twin's as-built robot and lab",
             "the fitted E also absorbs the as-built diameters (the model's I is the nominal one)"]
    if s.get("step_response"):
        st = s["step_response"]
        notes.append(f"step response: true = fit of the twin's true bend (its FFT peak "
                     f"{st['twin']['omega_n_fft_rad_s']:.4g} rad/s); M robot = M_eff - m_w D^2, nominal model "
                     f"{st['twin']['nominal_inertia_kg_m2']:.4g} kg m2")
    return format_text_table(header, rows, title=title, notes=notes, float_format="{:.5g}")


add_arguments, main = entry_points(__name__)


if __name__ == "__main__":
    sys.exit(script_main(sys.modules[__name__]))
