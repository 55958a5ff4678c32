"""Which parameters the push estimators' model uses: nominal, calibrated or the twin's true ones.

* ``nominal``: the nominal preset with the configured modulus law
  (:func:`scenarios.experiments.push_pipeline.estimator_model`);
* ``calibrated``: the nominal preset with the identified E(β) (piecewise form) and μ of a
  calibration (:class:`estimators.calibration.Calibration`); the gauge correction
  (reading − offset)/gain is applied to the log's raw tensions before estimation. Read from
  the file in the config key ``calibration``, or, when that is "", identified by the
  ``calibrate`` protocol on a separate twin of the same robot with another noise seed
  (:data:`CALIBRATION_SEED_OFFSET` + seed), cached per robot/seed within the process;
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
from scenarios.experiments import calibrate

__all__ = ["PARAMS", "CALIBRATION_SEED_OFFSET", "EstimatorParams", "resolve", "separate_calibration",
           "corrected_log"]

PARAMS = ("nominal", "calibrated", "true")
CALIBRATION_SEED_OFFSET = 1000  # the separate calibration twin's seed = offset + the push seed

_ESTIMATOR_LAWS = ("eq44", "eq45", "eq46")  # twin laws the estimators' model also has
_CACHE: dict = {}


@dataclass(frozen=True)
class EstimatorParams:
    """The estimators' model and where its parameters came from.

    Attributes:
        source: one of :data:`PARAMS`.
        law: the modulus law's name, as in summary.json.
        model: the estimators' :class:`AnalyticModel`.
        calibration: the :class:`Calibration` used (``calibrated`` only), else None.
        origin: the calibration file, or "separate run seed N", or "".
    """

    source: str
    law: str
    model: AnalyticModel
    calibration: Calibration | None = None
    origin: str = ""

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
        return out


def separate_calibration(robot, *, seed: int, material: str, friction: bool, routing: str) -> Calibration:
    """The ``calibrate`` protocol (default weights) on a separate twin, seed ``offset + seed``; cached."""
    cal_seed = CALIBRATION_SEED_OFFSET + seed
    key = (repr(robot), cal_seed, material, friction, routing)
    if key not in _CACHE:
        config = calibrate.CalibrateConfig(material=material, friction=friction, routing=routing)
        _CACHE[key] = calibrate.identify(config, robot=robot, seed=cal_seed)[2]
    return _CACHE[key]


def resolve(params: str, calibration_file: str, *, robot, seed: int, material: str, friction: bool,
            routing: str, nominal, **model_kwargs) -> EstimatorParams:
    """The estimators' parameters for ``params`` (one of :data:`PARAMS`).

    Args:
        nominal: () -> (law, AnalyticModel), the nominal preset's model.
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
    if calibration_file:
        cal, origin = load_calibration(calibration_file), str(calibration_file)
    else:
        cal = separate_calibration(robot, seed=seed, material=material, friction=friction, routing=routing)
        origin = f"separate calibration run, seed {CALIBRATION_SEED_OFFSET + seed}"
    model = cal.model(robot, friction=friction, routing=routing, **model_kwargs)
    return EstimatorParams("calibrated", "calibrated piecewise", model, cal, origin)


def corrected_log(log: MeasurementLog, params: EstimatorParams) -> MeasurementLog:
    """``log`` with the gauge correction of a calibration applied to its raw tensions (N, 3) N."""
    if params.calibration is None:
        return log
    return dataclasses.replace(log, tensions=np.ascontiguousarray(params.calibration.gauges.correct(log.tensions)),
                               copy=False)  # the other columns shared, not copied
