"""Predicted wrench covariance: exact for a linear map, equal to Monte Carlo through EIFS."""

import numpy as np
import pytest

from estimators import AnalyticModel, Measurement
from estimators.observability import _rotvec_matrix, observability, predicted_wrench_covariance
from estimators.observers import EIFS
from models import load_robot

ROBOT = load_robot("paper-7disc")
NOISE = {"position_noise": 2e-4, "orientation_noise": 5e-3, "tension_noise": 0.01}


def eifs_fn(lc_mode):
    est = EIFS(AnalyticModel(ROBOT), lc_mode=lc_mode, q_source="orientation", nominal_lc=ROBOT.length)

    def fn(p, r, f):
        est.reset()
        return est.update(Measurement(time=0.0, tip_position=p, tip_rotation=r, tensions=f)).wrench
    return fn


def pose():
    model = AnalyticModel(ROBOT)
    q = np.array([0.6, 0.2, ROBOT.length - 2e-5])
    f = model.static_tensions(q, np.array([1.0, 0, 0, 0, 0, 0]))
    return model.tip_position(q), model.tip_rotation(q), f


def test_linear_map_is_exact():
    a = np.random.default_rng(0).normal(size=(6, 9))

    def fn(p, r, f):
        w = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / 2   # ≈ rotation vector
        return a @ np.concatenate([p, w, f])
    cov = predicted_wrench_covariance(fn, np.zeros(3), np.eye(3), np.zeros(3), **NOISE)
    var = np.repeat([2e-4**2, 5e-3**2, 0.01**2], 3)
    assert np.allclose(cov, (a * var) @ a.T, rtol=1e-6, atol=0)


@pytest.mark.parametrize("lc_mode", ["constant", "measured"])
def test_eifs_covariance_matches_monte_carlo(lc_mode):
    p, r, f = pose()
    fn = eifs_fn(lc_mode)
    cov = predicted_wrench_covariance(fn, p, r, f, **NOISE)
    rng = np.random.default_rng(1)
    w0 = fn(p, r, f)
    samples = np.array([fn(p + rng.normal(0, 2e-4, 3), r @ _rotvec_matrix(rng.normal(0, 5e-3, 3)),
                           f + rng.normal(0, 0.01, 3)) - w0 for _ in range(2000)])
    mc = np.std(samples[:, :3], axis=0)
    pred = np.sqrt(np.diag(cov)[:3])
    # 2000 samples: σ known to ~1.6 %; 10 % leaves room for the map's curvature at 5 mrad
    assert np.allclose(pred, mc, rtol=0.10), (pred, mc)
    rep = observability(cov)
    if lc_mode == "measured":   # Lc from mocap: the axial row E·A/L0 ≈ 9e5 N/m turns 0.2 mm into ~10² N
        assert rep.weakest_sigma > 10.0
        assert abs(rep.weakest_direction @ r[:, 2]) > 0.95   # along the end disc's axis


def test_bad_input():
    with pytest.raises(ValueError, match="position_noise = -1 is out of range"):
        predicted_wrench_covariance(lambda p, r, f: np.zeros(6), np.zeros(3), np.eye(3), np.zeros(3),
                                    position_noise=-1, orientation_noise=0, tension_noise=0)
    with pytest.raises(ValueError, match="rotation must have shape"):
        predicted_wrench_covariance(lambda p, r, f: np.zeros(6), np.zeros(3), np.eye(2), np.zeros(3), **NOISE)


# --- the noise propagated through each observer's equations, over time (x-push's peak pose) ---

from estimators.observability import direction_name, noisy_log, propagated_covariance, stationary_log  # noqa: E402
from estimators.observers import EFOGM, IFS  # noqa: E402


def paper_peak():
    """The paper's x-push at its peak: 500 g on cable 1, 1.5 N along +X; (p, R, F, wrench, q)."""
    w = np.array([1.5, 0, 0, 0, 0, 0])
    q = AnalyticModel(ROBOT, hanging_masses=(0.5, 0, 0)).solve_static(np.zeros(3), w)
    model = AnalyticModel(ROBOT)
    return model.tip_position(q), model.tip_rotation(q), model.static_tensions(q, w), w, q


def spread(observer, source="orientation"):
    """(predicted covariance dict, the equations' Monte-Carlo σ (3,) N, disc axis (3,))."""
    p, r, f, w, q = paper_peak()
    # 1 s burn-in: EFOGM's residual starts at 0 and converges as e^{−Kp t}
    cov = propagated_covariance(observer, stationary_log(p, r, f, rate=120.0, duration=2.0, wrench=w, q=q), 120,
                                **NOISE)
    long = stationary_log(p, r, f, rate=120.0, duration=4120 / 120.0, wrench=w, q=q)
    mc = observer.batch(noisy_log(long, seed=7, **NOISE)).wrench[120:, :3].std(axis=0)
    return cov, mc, r[:, 2]


def test_static_observer_response_is_the_static_map():
    """EIFS keeps no state: the impulse response over time is its sensitivity at one instant."""
    p, r, f, w, q = paper_peak()
    est = EIFS(AnalyticModel(ROBOT), lc_mode="constant", q_source="orientation", nominal_lc=ROBOT.length)
    fn = eifs_fn("constant")
    static = predicted_wrench_covariance(fn, p, r, f, **NOISE)
    over_time = propagated_covariance(est, stationary_log(p, r, f, rate=120.0, duration=0.5), 5, **NOISE)
    assert np.allclose(over_time["total"], static, rtol=1e-6, atol=1e-12)
    assert np.allclose(sum(over_time[k] for k in ("mocap_position", "mocap_orientation", "gauges")),
                       over_time["total"])


CASES = [(IFS, "constant", "orientation", {}), (IFS, "model", "position", {}),
         (EIFS, "constant", "orientation", {}), (EIFS, "model", "orientation", {}),
         (EIFS, "measured", "orientation", {}), (EIFS, "constant", "position", {}),
         (EFOGM, "constant", "orientation", {"friction": False}), (EFOGM, "oracle", "position", {"friction": False}),
         (EFOGM, "measured", "orientation", {"friction": False})]


@pytest.mark.parametrize("cls, mode, source, kw", CASES, ids=[f"{c.name}-{m}-{s}" for c, m, s, _ in CASES])
def test_predicted_sigma_matches_a_monte_carlo_of_the_equations(cls, mode, source, kw):
    """First-order σ of F̂ vs the estimator run on 4000 noisy samples of the still pose (seeded):
    within 10 % on every axis carrying at least 5 % of the largest σ (measured: 0.2–3.5 %; the
    Monte-Carlo's own σ uncertainty ~1–4 %, EFOGM's output being low-passed by Kp = 12 /s)."""
    cov, mc, _ = spread(cls(AnalyticModel(ROBOT), lc_mode=mode, q_source=source, **kw))
    pred = np.sqrt(np.diag(cov["total"])[:3])
    big = pred > 0.05 * pred.max()
    assert np.allclose(pred[big], mc[big], rtol=0.10), (pred, mc)


def test_efogm_friction_linearisation_overstates_the_spread():
    """EFOGM's Q_f slides with tanh(ΔL̇/v_s), v_s = 1 mm/s, linearised at rest (slope 1/v_s), while
    the noise drives ΔL̇ to ~7 mm/s where tanh saturates: first order overstates σ(Fz) ~4× (measured
    0.156 vs 0.035 N). Without Q_f the prediction holds (test above)."""
    cov, mc, _ = spread(EFOGM(AnalyticModel(ROBOT), lc_mode="constant", q_source="orientation"))
    assert np.sqrt(cov["total"][2, 2]) > 2.5 * mc[2]


@pytest.mark.parametrize("cls, kw", [(EIFS, {}), (EFOGM, {"friction": False})], ids=["EIFS", "EFOGM"])
@pytest.mark.parametrize("mode", ["constant", "oracle", "measured"])
def test_paper_setup_poorly_observes_fz_through_the_axial_row(cls, kw, mode):
    """The paper's pipeline (q from the tip position) at the x-push peak: the largest σ of F̂ is
    Fz along the disc axis, the axial row — from the gauges (Lc constant or true: σ(Fz) ≈ √3·σ_F,
    EIFS 0.017 N against σ(Fx) 0.008 N, EFOGM 0.004 vs 0.002 N) or from the mocap's Lc (measured Lc: ~190 N)."""
    cov, _, axis = spread(cls(AnalyticModel(ROBOT), lc_mode=mode, q_source="position", **kw))
    rep = observability(cov["total"])
    assert direction_name(rep.weakest_direction, axis).startswith("Fz through the axial row")
    assert abs(rep.weakest_direction @ axis) > 0.9


def test_direction_name_and_bad_input():
    assert direction_name([0, 0, 1], [0, 0, 1]).startswith("Fz through the axial row")
    assert direction_name([1, 0, 0.1], [0, 0, 1]).startswith("Fx through the bending rows")
    with pytest.raises(ValueError, match="start"):
        propagated_covariance(EIFS(AnalyticModel(ROBOT)), stationary_log(*paper_peak()[:3], rate=120.0,
                                                                         duration=0.1), 0, **NOISE)


def test_vectorised_rotation_vectors_equal_the_per_sample_formula():
    """noisy_log's exp([δω]×) of every sample at once: bit for bit :func:`_rotvec_matrix` (the noise
    stream, hence every Monte-Carlo number, stays the same), the small-angle branch included."""
    from estimators.observability import _rotvec_matrices
    rng = np.random.default_rng(4)
    w = np.concatenate([rng.normal(0.0, s, (2000, 3)) for s in (5e-3, 1.0, 1e-13)] + [np.zeros((1, 3))])
    assert np.array_equal(_rotvec_matrices(w), np.array([_rotvec_matrix(x) for x in w]))


def _one_batch_per_perturbed_log(observer, log, start):
    """The reference: for every sensor block, direction and sign, a fresh full batch of the log
    perturbed at ``start``; Σ of the central-difference responses (propagated_covariance's definition)."""
    from estimators.observability import _STEPS, SENSORS, _perturbed
    sig = (NOISE["position_noise"], NOISE["orientation_noise"], NOISE["tension_noise"])
    out = {}
    for block, name in enumerate(SENSORS):
        h, cov = _STEPS[block], np.zeros((6, 6))
        for i in range(3):
            w = [observer.batch(_perturbed(log, start, block, i, s * h)).wrench[start:] for s in (1.0, -1.0)]
            resp = (w[0] - w[1]) / (2 * h)
            cov += sig[block] ** 2 * resp.T @ resp
        out[name] = cov
    out["total"] = sum(out[n] for n in SENSORS)
    return out


def test_propagated_covariances_equal_a_full_batch_per_perturbed_log():
    """One prefix run per observer, copies continued over each perturbed log and the simulated Lc
    shared: bit for bit the definition (a fresh batch of every perturbed log), every Lc mode's
    path (the ``simulated`` one's RK4 included) and observers with memory (EFOGM)."""
    from estimators.observability import propagated_covariances
    p, r, f, w, q = paper_peak()
    model = AnalyticModel(ROBOT)
    log = stationary_log(p, r, f, rate=120.0, duration=0.4, wrench=w, q=q)
    observers = {(cls.name, mode): cls(model, lc_mode=mode, q_source="orientation", **kw)
                 for cls, kw in ((IFS, {}), (EIFS, {}), (EFOGM, {"gain": 20.0}))
                 for mode in ("constant", "model", "simulated", "oracle", "measured")}
    fast = propagated_covariances(observers, log, 12, **NOISE)
    for key, obs in observers.items():
        ref = _one_batch_per_perturbed_log(obs, log, 12)
        assert fast[key].keys() == ref.keys()
        for name in ref:
            assert np.array_equal(fast[key][name], ref[name]), (key, name)
    assert all(np.array_equal(propagated_covariance(obs, log, 12, **NOISE)["total"], fast[key]["total"])
               for key, obs in list(observers.items())[:2])


class _Slotted:
    __slots__ = ("a",)

    def __init__(self, a):
        self.a = a


class _Plain:
    def __init__(self, **kw):
        self.__dict__.update(kw)


def _same_graph(a, b, seen=None):
    """a and b equal structure and values, b sharing nothing mutable with a but the model."""
    import copy
    if isinstance(a, np.ndarray):
        assert type(b) is np.ndarray and a.dtype == b.dtype and a.shape == b.shape
        assert a.tobytes() == b.tobytes() and (a.size == 0 or not np.shares_memory(a, b))
    elif isinstance(a, dict):
        assert list(a) == list(b) and (a is not b or not a)
        for k in a:
            _same_graph(a[k], b[k])
    elif isinstance(a, (list, tuple)):
        assert type(a) is type(b) and len(a) == len(b)
        for u, v in zip(a, b):
            _same_graph(u, v)
    elif hasattr(a, "__dict__") and not isinstance(a, AnalyticModel):
        assert type(a) is type(b) and a is not b
        _same_graph(vars(a), vars(b))
    else:
        assert a == b or a is b or copy.deepcopy(a) == b


def test_observer_copy_is_deepcopy_sharing_the_model():
    """estimators.observability._copy against copy.deepcopy(observer, {id(model): model}): the
    same graph (shared parts shared once, arrays in their memory order, slots and copy hooks
    through deepcopy) and, for every observer after some samples, the same continuation."""
    import copy
    from estimators.observability import _copy, _deep_copy
    shared = np.arange(6.0).reshape(2, 3)
    box = [1, 2]
    graph = _Plain(a=shared, b=shared[:, 1], c=(box, box, 3.0), d={"x": np.asfortranarray(shared), 2: "s"},
                   e=_Slotted(np.ones(2)), f=(1, "a"), g=np.array([None, 1], dtype=object), h=box)
    graph.self = graph
    out = _deep_copy(graph, {})
    ref = copy.deepcopy(graph)
    assert out.self is out and out.a is not shared and out.c[0] is out.c[1] is out.h and out.f is graph.f
    assert out.d["x"].flags.f_contiguous and type(out.e) is _Slotted and out.e.a is not graph.e.a
    assert out.b.strides == ref.b.strides and out.d["x"].strides == ref.d["x"].strides
    for name in ("a", "b", "d"):
        _same_graph(getattr(graph, name), getattr(out, name))
        _same_graph(getattr(ref, name), getattr(out, name))
    p, r, f, w, q = paper_peak()
    model = AnalyticModel(ROBOT)
    log = stationary_log(p, r, f, rate=120.0, duration=0.3, wrench=w, q=q)
    from estimators.shape import SAFE
    observers = [cls(model, lc_mode=mode, q_source="orientation") for cls in (IFS, EIFS, EFOGM)
                 for mode in ("constant", "simulated", "measured")] + [SAFE(model)]
    for obs in observers:
        obs.batch(log.segment(0, 12), reset=True)
        own = getattr(obs, "model", None)   # SAFE keeps its own rod: copied whole
        fast, slow = _copy(obs), copy.deepcopy(obs, {} if own is None else {id(own): own})
        assert fast is not obs and (own is None or fast.model is own)
        _same_graph(obs, fast)
        rest = log.segment(12, len(log))
        assert fast.batch(rest, reset=False).wrench.tobytes() == slow.batch(rest, reset=False).wrench.tobytes()
