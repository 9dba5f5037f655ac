"""Fuzzy supervisor: membership function (eq. 144, corrected) and γ (eqs. 146–150)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from flexbase.supervisors import CASES, MU_MAX, FuzzySupervisor, membership
from hypothesis import given, settings
from hypothesis import strategies as st

from flexbase_env.observation import OBS_DIM, PD, THETAD


def mu_by_hand(r: float, b: float, d: float) -> float:
    return (math.exp(b**2 / (1 - r) ** 2) - math.exp(b**2)) / (
        math.exp(b**2 / (1 - d) ** 2) - math.exp(b**2)
    )


def obs_with(thetad=(0.0, 0.0, 0.0), pd=(0.0, 0.0)) -> np.ndarray:
    o = np.zeros(OBS_DIM)
    o[THETAD] = thetad
    o[PD] = pd
    return o


# ---------------------------------------------------------------- membership
@pytest.mark.parametrize("case", sorted(CASES))
def test_membership_zero_at_rest_and_one_at_truth_factor(case):
    b, d = CASES[case]
    assert membership(0.0, b, d) == 0.0
    assert membership(d, b, d) == pytest.approx(1.0, rel=1e-12)


@pytest.mark.parametrize("case", sorted(CASES))
def test_membership_matches_formula(case):
    b, d = CASES[case]
    r = np.array([1e-6, 0.1, 0.3, 0.5, 0.7, 0.9, 0.95, 0.98])
    expected = [mu_by_hand(x, b, d) for x in r]
    np.testing.assert_allclose(membership(r, b, d), expected, rtol=1e-9)


@pytest.mark.parametrize("case", sorted(CASES))
def test_membership_strictly_increasing_below_saturation(case):
    b, d = CASES[case]
    r = np.linspace(0.0, 0.99, 2000)
    mu = membership(r, b, d)
    assert np.all(np.diff(mu) > 0)
    # non-decreasing all the way through the limit and beyond
    r2 = np.concatenate([np.linspace(0.0, 0.99999, 5000), [1.0, 1.5, 10.0, 1e300, np.inf]])
    assert np.all(np.diff(membership(r2, b, d)) >= 0)


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("r", [0.999, 1.0, 1.0 + 1e-12, 1.5, 10.0, np.inf])
def test_membership_finite_near_and_beyond_limit(case, r):
    b, d = CASES[case]
    with np.errstate(all="raise"):  # no overflow warnings either
        mu = membership(r, b, d)
    assert np.isfinite(mu) and mu >= 1.0
    if r >= 1.0:
        assert mu == MU_MAX


def test_membership_vectorised_shape():
    r = np.linspace(0, 2, 12).reshape(3, 4)
    assert membership(r, 0.15, 0.75).shape == (3, 4)


def test_case4_below_case3_below_truth_factor():
    """Thesis §7.3: case 4 has a lower importance profile than case 3 from 0 to 0.85."""
    r = np.linspace(1e-4, 0.85, 500, endpoint=False)
    assert np.all(membership(r, *CASES["case4"]) < membership(r, *CASES["case3"]))


def test_larger_truth_factor_delays_importance():
    r = np.linspace(0.01, 0.7, 100)
    assert np.all(membership(r, *CASES["case1"]) > membership(r, *CASES["case2"]))
    assert np.all(membership(r, *CASES["case2"]) > membership(r, *CASES["case3"]))


@pytest.mark.parametrize(
    "b,d,field",
    [
        (0.0, 0.5, "b"),
        (-1, 0.5, "b"),
        (math.nan, 0.5, "b"),
        (0.1, 0.0, "d"),
        (0.1, 1.0, "d"),
        (0.1, math.inf, "d"),
    ],
)
def test_membership_bad_parameters(b, d, field):
    with pytest.raises(ValueError, match=rf"^{field} "):
        membership(0.5, b, d)


def test_membership_rejects_negative_r():
    with pytest.raises(ValueError, match="r"):
        membership(-0.1, 0.15, 0.75)


# ---------------------------------------------------------------- supervisor γ
def test_gamma_hand_computed_case1_135():
    sup = FuzzySupervisor.from_case("case1", speed_limit_deg_s=135)
    xstar = 135.0 * math.pi / 180.0
    # largest |θ̇| is joint 2 (negative sign must not matter)
    r = 2.0 / xstar
    mu1 = (math.exp(0.15**2 / (1 - r) ** 2) - math.exp(0.15**2)) / (
        math.exp(0.15**2 / (1 - 0.75) ** 2) - math.exp(0.15**2)
    )
    expected = mu1 / (mu1 + 1.0)
    g, _ = sup.predict(obs_with((1.0, -2.0, 0.5), (0.01, 0.0)))
    assert g.shape == (1,) and g.dtype == np.float32
    assert g[0] == pytest.approx(expected, rel=1e-6)
    assert sup.last_rule_strengths["R1"][0] == pytest.approx(mu1, rel=1e-9)
    assert sup.last_rule_strengths["R2"][0] == 1.0


def test_gamma_hand_computed_case4_45_batch():
    sup = FuzzySupervisor.from_case("case4", speed_limit_deg_s=45)
    xstar = 45.0 * math.pi / 180.0  # 0.785398 rad/s
    b, d = 0.20, 0.85
    mu_d = math.exp(b**2 / (1 - d) ** 2) - math.exp(b**2)
    r_a = 0.3 / xstar
    r_b = 0.7 / xstar
    mu_a = (math.exp(b**2 / (1 - r_a) ** 2) - math.exp(b**2)) / mu_d
    mu_b = (math.exp(b**2 / (1 - r_b) ** 2) - math.exp(b**2)) / mu_d
    obs = np.stack(
        [
            obs_with((0.0, 0.3, -0.1), (0.0, -1e-3)),  # R1 from joint 2
            obs_with((0.2, 0.1, -0.7), (0.5, 0.5)),  # R1 from joint 3
            obs_with((0.0, 0.3, 0.0), (0.0, 0.0)),  # base at rest → γ = 1
        ]
    )
    g, _ = sup.predict(obs)
    assert g.shape == (3, 1)
    np.testing.assert_allclose(g[:, 0], [mu_a / (mu_a + 1), mu_b / (mu_b + 1), 1.0], rtol=1e-6)
    s = sup.rule_strengths(obs)
    np.testing.assert_allclose(s["R1"], [mu_a, mu_b, mu_a], rtol=1e-9)
    np.testing.assert_array_equal(s["R2"], [1.0, 1.0, 0.0])


def test_gamma_is_half_at_truth_factor():
    sup = FuzzySupervisor(b=0.15, d=0.8, speed_limit_deg_s=90)
    g, _ = sup.predict(obs_with((0.8 * math.radians(90), 0, 0), (0.1, 0.0)))
    assert g[0] == pytest.approx(0.5, abs=1e-6)


def test_gamma_tends_to_one_at_speed_limit():
    sup = FuzzySupervisor.from_case("case3", speed_limit_deg_s=135)
    lim = math.radians(135)
    fr = np.array([0.0, 0.5, 0.85, 0.9, 0.95, 0.99, 0.999, 1.0, 1.2, 10.0])
    obs = np.stack([obs_with((0.0, f * lim, 0.0), (0.2, 0.1)) for f in fr])
    g = sup.predict(obs)[0][:, 0]
    assert g[0] == 0.0  # robot at rest, base moving: pure vibration damping
    assert np.all(np.diff(g) >= 0) and np.all(np.diff(g[:5]) > 0)
    assert g[2] == pytest.approx(0.5, abs=1e-6)
    assert g[6] > 1 - 1e-6
    assert np.all(g[7:] == 1.0)
    assert np.all(np.isfinite(g)) and np.all(g <= 1.0)


@pytest.mark.parametrize("idle", [1.0, 0.0, 0.3])
def test_idle_gamma_at_rest(idle):
    sup = FuzzySupervisor.from_case("case2", idle_gamma=idle)
    assert sup.predict(obs_with())[0][0] == pytest.approx(idle)


def test_base_at_rest_robot_moving_gives_one():
    sup = FuzzySupervisor.from_case("case1")
    assert sup.predict(obs_with((0.01, 0.0, 0.0), (0.0, 0.0)))[0][0] == 1.0


def test_from_case_parameters_and_default_limit():
    for case, (b, d) in CASES.items():
        sup = FuzzySupervisor.from_case(case)
        assert (sup.b, sup.d, sup.speed_limit_deg_s, sup.case) == (b, d, 135.0, case)
    assert CASES == {
        "case1": (0.15, 0.75),
        "case2": (0.15, 0.80),
        "case3": (0.15, 0.85),
        "case4": (0.20, 0.85),
    }
    with pytest.raises(ValueError, match="case"):
        FuzzySupervisor.from_case("case5")


@pytest.mark.parametrize(
    "kwargs,field",
    [
        ({"b": 0.0, "d": 0.5}, "b"),
        ({"b": 0.1, "d": 1.2}, "d"),
        ({"b": 0.1, "d": 0.5, "speed_limit_deg_s": 0}, "speed_limit_deg_s"),
        ({"b": 0.1, "d": 0.5, "speed_limit_deg_s": math.inf}, "speed_limit_deg_s"),
        ({"b": 0.1, "d": 0.5, "idle_gamma": 1.5}, "idle_gamma"),
    ],
)
def test_fuzzy_parameter_validation(kwargs, field):
    with pytest.raises(ValueError, match=field):
        FuzzySupervisor(**kwargs)


finite_or_not = st.floats(allow_nan=True, allow_infinity=True, width=32)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.lists(finite_or_not, min_size=OBS_DIM, max_size=OBS_DIM), min_size=1, max_size=5),
    st.sampled_from(sorted(CASES)),
)
def test_gamma_always_finite_in_unit_interval(rows, case):
    sup = FuzzySupervisor.from_case(case)
    with np.errstate(all="raise"):
        g, _ = sup.predict(np.array(rows, dtype=np.float32))
    assert g.shape == (len(rows), 1)
    assert np.all(np.isfinite(g)) and np.all((g >= 0) & (g <= 1))


def test_rule_strengths_validates_shape():
    with pytest.raises(ValueError, match=rf"\({OBS_DIM},\)"):
        FuzzySupervisor.from_case("case1").rule_strengths(np.zeros(OBS_DIM + 2))
