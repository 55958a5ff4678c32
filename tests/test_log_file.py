"""Lab-log files (estimators.log_file) and ``ctwin estimate``: schema, validation, replay."""

import csv

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from estimators import MeasurementLog
from estimators.calibration import Calibration, GaugeCalibration
from estimators.log_file import load_log, log_columns, quaternion_to_matrix, save_log
from estimators.lc_modes import USES_KNOWN_PUSH
from estimators.modulus import PiecewiseLinearModulus
from scenarios.cli.main import main as ctwin
from scenarios.experiments import estimate_log
from scenarios.io import names


def _read_csv(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    data = np.array(rows[1:], dtype=float)
    return {h: data[:, i] for i, h in enumerate(rows[0])}


def _write_csv(path, cols):
    names = list(cols)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        w.writerows(zip(*[cols[n] for n in names]))


def _synthetic(n=20, seed=0) -> MeasurementLog:
    rng = np.random.default_rng(seed)
    rot = Rotation.from_rotvec(rng.normal(0, 0.1, (n, 3))).as_matrix()
    return MeasurementLog(time=np.arange(n) / 120.0, tip_position=np.array([0.03, 0.0, 0.37]) + rng.normal(0, 1e-3, (n, 3)),
                          tip_rotation=rot, tensions=rng.uniform(0, 5, (n, 3)),
                          true_wrench=rng.normal(0, 1, (n, 6)))


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_save_then_load_is_exact(tmp_path, suffix):
    log = _synthetic()
    back = load_log(save_log(log, tmp_path / f"log{suffix}"))
    for name in ("time", "tip_position", "tip_rotation", "tensions", "true_wrench", "q_orientation"):
        assert np.array_equal(getattr(back, name), getattr(log, name)), name
    assert back.true_q is None


def test_quaternion_is_scalar_first_and_maps_disc_axes_to_the_base():
    """Against scipy's independent conversion (scalar-last there)."""
    r = Rotation.from_rotvec(np.random.default_rng(1).normal(0, 1, (50, 3)))
    xyzw = r.as_quat()
    wxyz = np.column_stack([xyzw[:, 3], xyzw[:, :3]])
    assert np.allclose(quaternion_to_matrix(wxyz), r.as_matrix(), atol=1e-14)
    assert np.allclose(quaternion_to_matrix(-wxyz), r.as_matrix(), atol=1e-14)   # q and −q alike


def test_quaternion_log_equals_matrix_log(tmp_path):
    log = _synthetic()
    cols = {k: v for k, v in log_columns(log).items() if not k.startswith("R")}
    xyzw = Rotation.from_matrix(log.tip_rotation).as_quat()
    cols.update(qw=xyzw[:, 3], qx=xyzw[:, 0], qy=xyzw[:, 1], qz=xyzw[:, 2])
    _write_csv(tmp_path / "q.csv", {k: [repr(float(x)) for x in v] for k, v in cols.items()})
    back = load_log(tmp_path / "q.csv")
    assert np.allclose(back.tip_rotation, log.tip_rotation, atol=1e-14)


def _broken(tmp_path, edit):
    cols = {k: [repr(float(x)) for x in v] for k, v in log_columns(_synthetic()).items()}
    edit(cols)
    _write_csv(tmp_path / "bad.csv", cols)
    return tmp_path / "bad.csv"


@pytest.mark.parametrize("edit, message", [
    (lambda c: c.pop("tension_2_N"), r"missing column\(s\) \['tension_2_N'\]"),
    (lambda c: c["time_s"].__setitem__(5, c["time_s"][3]), "strictly increasing; row 6"),
    (lambda c: c["tip_y_m"].__setitem__(4, ""), "'tip_y_m' row 5 is nan"),
    (lambda c: c["ref_Fz_N"].__setitem__(2, "nan"), "'ref_Fz_N' row 3"),
    (lambda c: c.update({k: [repr(1000 * float(x)) for x in c[k]] for k in ("tip_x_m", "tip_y_m", "tip_z_m")}),
     "millimetres"),
    (lambda c: c["R11"].__setitem__(0, "2.0"), "not a rotation matrix"),
    (lambda c: c.update(time_s=[repr(1000 * float(x)) for x in c["time_s"]]), "milliseconds"),
    (lambda c: c["tension_1_N"].__setitem__(0, "abc"), "'tension_1_N' holds 'abc'"),
    (lambda c: [c.pop(k) for k in ("ref_Fx_N", "ref_Fy_N", "ref_Fz_N")], "moments without reference forces"),
])
def test_bad_logs_are_refused_naming_the_column(tmp_path, edit, message):
    with pytest.raises(ValueError, match=message):
        load_log(_broken(tmp_path, edit))


def test_bad_quaternion_and_suffix(tmp_path):
    cols = {k: v for k, v in log_columns(_synthetic()).items() if not k.startswith("R")}
    cols.update(qw=np.full(20, 0.9), qx=np.zeros(20), qy=np.zeros(20), qz=np.zeros(20))
    _write_csv(tmp_path / "q.csv", cols)
    with pytest.raises(ValueError, match="not a unit quaternion"):
        load_log(tmp_path / "q.csv")
    with pytest.raises(ValueError, match="suffix '.txt'"):
        load_log(_write_csv(tmp_path / "x.txt", cols) or tmp_path / "x.txt")
    with pytest.raises(ValueError, match="does not exist"):
        load_log(tmp_path / "none.csv")


def test_reference_forces_alone_give_zero_moments(tmp_path):
    cols = {k: v for k, v in log_columns(_synthetic()).items() if not k.startswith("ref_M")}
    _write_csv(tmp_path / "f.csv", {k: [repr(float(x)) for x in v] for k, v in cols.items()})
    log = load_log(tmp_path / "f.csv")
    assert np.array_equal(log.true_wrench[:, 3:], np.zeros((20, 3)))
    assert np.array_equal(log.true_wrench[:, :3], _synthetic().true_wrench[:, :3])


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_twin_log_file_replays_the_in_process_estimates_bit_for_bit(tmp_path, short_push, suffix):
    """twin → log file → ``ctwin estimate`` gives exactly the x-push estimates: the file holds
    every float exactly (repr / float64), and the command runs the same estimate stage with
    the same model on the same arrays, so every operation repeats in the same order."""
    config, run, _, estimates, _ = short_push
    path = save_log(run.log, tmp_path / f"lab{suffix}")
    assert ctwin(["estimate", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    force = _read_csv(tmp_path / "out" / "force.csv")
    estimates = {k: v for k, v in estimates.items()   # estimate's default: sensorless Lc modes only
                 if k.estimator in ("IFS", "EIFS", "EFOGM") and k.lc_mode not in USES_KNOWN_PUSH}
    assert len(estimates) == 12
    for key, est in estimates.items():
        for a, ax in enumerate("xyz"):
            assert np.array_equal(force[names.column(names.force(ax, key.label))], est.wrench[:, a]), (key, ax)
    assert np.array_equal(force[names.column(names.force("x", "true"))], run.log.true_wrench[:, 0])


def test_calibration_corrects_the_gauges_and_sets_the_model(tmp_path, robot7, short_push):
    log = short_push[1].log
    gauges = GaugeCalibration(offset=np.array([0.1, -0.05, 0.02]), gain=np.array([1.02, 0.98, 1.0]))
    law = PiecewiseLinearModulus("calibrated", (0.0, 0.3), (60e9, 50e9), (-10e9, 0.0))
    cal = Calibration(robot=robot7.name, gauges=gauges, modulus=law, modulus_se=(0.0,) * 4,
                      smooth=(60e9, 40e9, 0.3, 2.0), smooth_se=(0.0,) * 4, friction_coefficient=0.2,
                      friction_coefficient_se=0.0, rms_residual=0.0, n_points=10, beta_range=(0.0, 0.5),
                      source="test")
    cal.save(tmp_path / "cal.toml")
    save_log(log, tmp_path / "lab.csv")
    assert ctwin(["estimate", str(tmp_path / "lab.csv"), "--calibration", str(tmp_path / "cal.toml"),
                  "--set", 'estimators=["EIFS"]', "--out", str(tmp_path / "out"), "--quiet"]) == 0
    force = _read_csv(tmp_path / "out" / "force.csv")
    tension = _read_csv(tmp_path / "out" / "tension.csv")
    assert np.array_equal(tension[names.column(names.tension(1, "measured"))], (log.tensions[:, 0] - 0.1) / 1.02)
    corrected = MeasurementLog(time=log.time, tip_position=log.tip_position, tip_rotation=log.tip_rotation,
                               tensions=gauges.correct(log.tensions), true_wrench=log.true_wrench)
    config = estimate_log.EstimateConfig(estimators=("EIFS",))
    _, model = estimate_log.estimator_model(config, robot7, cal)
    assert model.params.friction_coefficient == 0.2
    mine = estimate_log.run_log(config, robot=robot7, log=corrected, calibration=cal)
    assert np.array_equal(force[names.column(names.force("x", "EIFS/model"))], mine.series["force/x/EIFS/model"])
    assert "oracle" not in mine.summary["lc_modes"]   # the log without true q


def test_estimate_refuses_oracle_only_without_true_q(robot7):
    log = _synthetic()
    with pytest.raises(ValueError, match="oracle"):
        estimate_log.run_log(estimate_log.EstimateConfig(lc_modes=("oracle",)), robot=robot7, log=log)


def test_shipped_example_log_loads():
    from pathlib import Path
    path = Path(__file__).parents[1] / "examples" / "x-push-log.csv"
    log = load_log(path)
    assert 200 <= len(log) <= 1000 and log.true_wrench is not None and path.stat().st_size < 400_000


def test_x_push_save_log_then_estimate(tmp_path):
    """``ctwin x-push --save-log`` writes the schema; ``ctwin estimate`` on it, with the calibration the
    run used (written beside its summary), gives the run's forces."""
    log_path = tmp_path / "lab.csv"
    assert ctwin(["x-push", "--set", "preroll_s=0.1", "--set", "ramp_s=0.3", "--set", "hold_s=0.0",
                  "--set", "simulate_model=false", "--set", 'lc_modes=["constant", "model"]',
                  "--set", 'estimators=["IFS", "EIFS", "EFOGM"]',
                  "--save-log", str(log_path), "--out", str(tmp_path / "run"), "--quiet"]) == 0
    assert ctwin(["estimate", str(log_path), "--set", 'lc_modes=["constant", "model"]',
                  "--calibration", str(tmp_path / "run" / "calibration.toml"),
                  "--out", str(tmp_path / "est"), "--quiet"]) == 0
    run, est = _read_csv(tmp_path / "run" / "force.csv"), _read_csv(tmp_path / "est" / "force.csv")
    forces = [c for c in run if c != names.TIME_COLUMN]
    assert len(forces) == 3 * 7 and all(np.array_equal(run[c], est[c]) for c in forces)
    with pytest.raises(SystemExit):   # only scenarios with a lab log take --save-log
        ctwin(["hanging-weights", "--save-log", str(tmp_path / "x.csv")])
