"""Which parameters the push estimators' model uses: calibrated (the default), nominal or the twin's true ones.

* ``calibrated``: the nominal preset with the identified E(β) (piecewise form) and μ of a
  calibration (:class:`estimators.calibration.Calibration`); the gauge correction
  (reading − offset)/gain is applied to the log's raw tensions before estimation. Read from
  the file in the config key ``calibration``, or, when that is "", identified by the
  ``calibrate`` protocol (:func:`separate_protocol`) on a separate twin of the same as-built
  robot with another noise seed (:data:`CALIBRATION_SEED_OFFSET` + seed): kept per robot/seed
  within the process and in the on-disk cache (:mod:`scenarios.experiments.calibration_cache`);
* ``nominal``: the nominal preset with the configured modulus law
  (:func:`scenarios.experiments.push_pipeline.estimator_model`), for attribution;
* ``true``: the twin's own preset, material law and μ (attribution only); a linear or
  superelastic ("niti") twin has no fitted law of the estimators' and gives the constant
  modulus (the preset's Ea).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from estimators import AnalyticModel, MeasurementLog
from estimators.calibration import Calibration, load_calibration
from scenarios.experiments import calibrate, calibration_cache

__all__ = ["PARAMS", "CALIBRATION_SEED_OFFSET", "SEPARATE_PROTOCOL", "EstimatorParams", "resolve",
           "separate_protocol", "separate_calibration", "corrected_log"]

PARAMS = ("nominal", "calibrated", "true")
CALIBRATION_SEED_OFFSET = 1000  # the separate calibration twin's seed = offset + the push seed

_ESTIMATOR_LAWS = ("eq44", "eq45", "eq46")  # twin laws the estimators' model also has
# the separate run's protocol: the calibrate defaults (15 levels up and down on each cable) with a
# 0.25 s window and settle tolerance 1e-5 m/s; identifies the same parameters as the defaults within
# their standard errors at 55-75 % of the CPU time (docs/calibration.md, tests/test_calibration_protocol.py)
SEPARATE_PROTOCOL = {"measure_s": 0.25, "settle_tol": 1e-5}
_CACHE: dict = {}  # in-process: key -> (Calibration, how it was obtained)


@dataclass(frozen=True)
class EstimatorParams:
    """The estimators' model and where its parameters came from.

    Attributes:
        source: one of :data:`PARAMS`.
        law: the modulus law's name, as in summary.json.
        model: the estimators' :class:`AnalyticModel`.
        calibration: the :class:`Calibration` used (``calibrated`` only), else None.
        origin: the calibration file, or "separate run seed N", or "".
        calibration_key: the separate run's cache key (sha256 hex), else "".
        status: how the calibration was obtained in this process: "file <path>",
            "cached <path>" or "identified, separate run seed N" (not in :meth:`summary`, which
            a replay must reproduce bit for bit whether or not the cache is warm).
    """

    source: str
    law: str
    model: AnalyticModel
    calibration: Calibration | None = None
    origin: str = ""
    calibration_key: str = ""
    status: str = ""

    def summary(self) -> dict:
        """JSON-ready record of the parameters used."""
        out = {"source": self.source, "modulus": self.law, "origin": self.origin,
               "friction_coefficient": float(self.model.params.friction_coefficient),
               "youngs_modulus_Pa": float(self.model.params.backbone_youngs_modulus)}
        if self.calibration is not None:
            g = self.calibration.gauges
            out.update(gauge_offset_N=[float(v) for v in g.offset], gauge_gain=[float(v) for v in g.gain],
                       modulus_breaks_rad=list(self.calibration.modulus.breaks),
                       modulus_c0_Pa=list(self.calibration.modulus.c0))
            if self.calibration.step is not None:   # the step response's inertia and damping in the model
                out.update(step_omega_n_rad_s=self.calibration.step.omega_n, bending_damping_N_m_s_per_rad=float(
                    self.model.bending_damping), bending_inertia_kg_m2=self.calibration.step.robot_inertia)
        if self.calibration_key:
            out["calibration_key"] = self.calibration_key
        return out


def separate_protocol(*, material: str, friction: bool, routing: str, as_built: int = 0) -> calibrate.CalibrateConfig:
    """The separate calibration run's protocol (:data:`SEPARATE_PROTOCOL`) on the given twin."""
    return calibrate.CalibrateConfig(material=material, friction=friction, routing=routing, as_built=as_built,
                                     **SEPARATE_PROTOCOL)


def _separate(robot, *, seed: int, material: str, friction: bool, routing: str, as_built: int,
              cache: bool) -> tuple[Calibration, str, str]:
    """(Calibration, status, cache key) of the separate run; in-process, then on-disk cache."""
    cal_seed = CALIBRATION_SEED_OFFSET + seed
    config = separate_protocol(material=material, friction=friction, routing=routing, as_built=as_built)
    key = calibration_cache.calibration_key(robot, as_built=as_built, seed=cal_seed, config=config)
    if key in _CACHE:
        return (*_CACHE[key], key)
    path = calibration_cache.cache_path(robot.name, key)
    cal = calibration_cache.load(path) if cache else None
    if cal is not None:
        status = f"cached {path}"
    else:
        cal = calibrate.identify(config, robot=robot, seed=cal_seed)[2]
        stored = calibration_cache.store(path, cal) if cache else None
        status = f"identified, separate run seed {cal_seed}" + (f" (cached to {stored})" if stored else "")
    _CACHE[key] = (cal, status)
    return cal, status, key


def separate_calibration(robot, *, seed: int, material: str, friction: bool, routing: str, as_built: int = 0,
                         cache: bool = True) -> Calibration:
    """The separate run's calibration: :func:`separate_protocol` on a twin of ``robot`` built as
    ``as_built`` (-1: as drawn), noise seed ``offset + seed``; identified once per process and, with
    ``cache``, stored in / read from the on-disk cache (:mod:`scenarios.experiments.calibration_cache`)."""
    return _separate(robot, seed=seed, material=material, friction=friction, routing=routing, as_built=as_built,
                     cache=cache)[0]


def resolve(params: str, calibration_file: str, *, robot, seed: int, material: str, friction: bool,
            routing: str, nominal, as_built: int = 0, cache: bool = True, **model_kwargs) -> EstimatorParams:
    """The estimators' parameters for ``params`` (one of :data:`PARAMS`).

    Args:
        nominal: () -> (law, AnalyticModel), the nominal preset's model.
        as_built: the twin's as-built seed (-1: as drawn): the separate calibration run's robot.
        cache: use the on-disk calibration cache for a separate run.
        model_kwargs: AnalyticModel keyword arguments (include_disc_mass, routing) besides
            the modulus and friction.
    """
    if params not in PARAMS:
        raise ValueError(f"config key 'estimator_params' = {params!r} is not one of {PARAMS}")
    if params == "nominal":
        law, model = nominal()
        return EstimatorParams("nominal", law, model)
    if params == "true":  # the twin's law; linear / niti twins: the constant modulus (no estimator law)
        law = material if material in _ESTIMATOR_LAWS else "constant"
        return EstimatorParams("true", law, AnalyticModel(robot, modulus=law, friction=friction, routing=routing,
                                                            **model_kwargs))
    key = ""
    if calibration_file:
        cal, origin = load_calibration(calibration_file), str(calibration_file)
        status = f"file {calibration_file}"
    else:
        cal, status, key = _separate(robot, seed=seed, material=material, friction=friction, routing=routing,
                                     as_built=as_built, cache=cache)
        origin = f"separate calibration run, seed {CALIBRATION_SEED_OFFSET + seed}"
    model = cal.model(robot, friction=friction, routing=routing, **model_kwargs)
    return EstimatorParams("calibrated", "calibrated piecewise", model, cal, origin, key, status)


def corrected_log(log: MeasurementLog, params: EstimatorParams) -> MeasurementLog:
    """``log`` with the gauge correction of a calibration applied to its raw tensions (N, 3) N."""
    if params.calibration is None:
        return log
    return dataclasses.replace(log, tensions=np.ascontiguousarray(params.calibration.gauges.correct(log.tensions)),
                               copy=False)  # the other columns shared, not copied
