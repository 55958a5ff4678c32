"""EIFS and EFOGM on the twin: a static tip force along X under the 500 g weight.

Tolerances from the first measurement (seed 0, default lab noise, linear twin, no
friction, q from orientation, true Lc), 7 discs: mean estimate over the last 0.5 s of a
1 s window after settling —
    Fx = 0.5 N:  EIFS Fx 0.5052, Fz −0.0200;  EFOGM Fx 0.5058 (converged), Fz −0.0194
    Fx = 1.0 N:  EIFS Fx 0.9975, Fz −0.0186;  EFOGM Fx 0.9981, Fz −0.0176
The residual (≤ 0.02 N in Fz, ≤ 0.006 N in Fx) is the non-constant-curvature bending
under a tip force, which a CC model cannot represent; the tolerances are about twice
that. With constant Lc the axial compression of the push is missed and Fz is off by
−0.1 to −0.27 N: asserted as well, as the paper's main error source.
"""

import pytest

from estimators.observers import EFOGM, EIFS


@pytest.fixture
def settled(settled_push_log, model7):
    fx, log = settled_push_log
    return fx, log, model7


@pytest.mark.parametrize("cls", [EIFS, EFOGM])
def test_static_x_force_recovered_with_true_lc(settled, cls):
    fx, log, model = settled
    w = cls(model, lc_mode="oracle", q_source="orientation").batch(log).wrench
    late = log.time >= log.time[0] + 0.5  # EFOGM: 6/Kp after its start from r = 0
    mean = w[late, :3].mean(axis=0)
    print(f"{cls.name} Fx={fx}: mean estimate {mean}")
    assert mean[0] == pytest.approx(fx, abs=0.015)
    assert abs(mean[1]) < 0.005
    assert abs(mean[2]) < 0.04


@pytest.mark.parametrize("cls", [EIFS, EFOGM])
def test_constant_lc_misses_the_axial_part(settled, cls):
    fx, log, model = settled
    w = cls(model, lc_mode="constant", q_source="orientation").batch(log).wrench
    late = log.time >= log.time[0] + 0.5
    assert w[late, 2].mean() < -0.08  # measured −0.10 (0.5 N) and −0.24 to −0.27 (1.0 N)
