"""Property-based fuzzing of ``FlexBase-v0``: random γ sequences (0, 1, values
outside [0, 1], tiny values) over random maneuvers (payload, reachable d_m, T_m) and random laws
and weightings never put a NaN or inf into an observation or a reward (nor into the numeric
``info`` entries), and every episode end is one of the documented ones.

The hard speed limit is drawn too: raised to 1e5 °/s, unstable runs reach the ``non_finite``
termination (state restored to the last finite one), whose observation and reward must stay
finite as well. (The numeric ``info`` entries of a ``non_finite`` step are checked by
``tests/test_env.py::test_non_finite_termination_info_finite``, not here.)

The draws span the whole validated range: payload up to ``PAYLOAD_MAX``,
T_m down to ``T_M_MIN``, every allowed sampling period dt, paths up to the robot's reach.
``test_any_maneuver_mapping_is_rejected_or_runs_finite`` feeds arbitrary mappings (missing
keys, out-of-range and non-finite numbers, unreachable paths, singular initial poses): each is
either rejected with a ``ConfigError`` at construction or runs finite.

Bounded so the file runs in a few seconds: ``duration_factor=1`` and at most ``MAX_STEPS`` steps
per example.
"""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from flexbase_env import LAWS, WEIGHTINGS, ConfigError
from flexbase_env.batch_task import INFO_KEYS
from flexbase_env.config import PAYLOAD_MAX, T_M_MIN, V0_ENV_SETTINGS
from flexbase_env.env import MIN_MANEUVER_STEPS, FlexBaseEnv
from flexbase_env.maneuver import path_reachable, robot_reach
from flexbase_env.model import FlexBaseModel

MAX_STEPS = 250
X0_REL = FlexBaseModel().ee_position_relative(FlexBaseModel().theta_initial)
R_OUT = robot_reach(FlexBaseModel().lengths[2:])[1]
DT_RANGE = (1e-4, 0.05)  # EnvConfig.dt
REASONS = {"", "joint_speed_limit", "singular_jacobian", "non_finite"}
NUMERIC_INFO = tuple(k for k in INFO_KEYS if k != "termination_reason")  # every other key

gamma_values = st.one_of(
    st.sampled_from([0.0, 1.0, 1e-5, 1e-12, 5e-324, 1.0 - 1e-12, -0.3, 1.7, -1e300, 1e300]),
    st.floats(0.0, 1.0),
    st.floats(-10.0, 10.0, allow_nan=False, allow_infinity=False),
)


@st.composite
def maneuvers(draw):
    dist = draw(st.floats(0.0, 1.6))
    ang = np.deg2rad(draw(st.floats(0.0, 360.0)))
    d_m = (float(dist * np.cos(ang)), float(dist * np.sin(ang)))
    assume(path_reachable(X0_REL, np.array(d_m), band=(0.05, R_OUT - 0.01)))
    return {
        "name": "fuzz",
        "payload_mass": draw(
            st.one_of(
                st.sampled_from([0.0, PAYLOAD_MAX]),
                st.floats(0.0, 2000.0),
                st.floats(0.0, PAYLOAD_MAX),
            )
        ),
        "d_m": d_m,
        "T_m": draw(st.one_of(st.just(T_M_MIN), st.floats(T_M_MIN, 5.0))),
    }


@settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
@given(
    maneuver=maneuvers(),
    law=st.sampled_from(LAWS),
    weighting=st.sampled_from(WEIGHTINGS),
    gammas=st.lists(gamma_values, min_size=1, max_size=40),
    hold=st.integers(1, 20),
    hard_limit=st.sampled_from([360.0, 720.0, 1e5]),
    dt=st.one_of(
        st.sampled_from([0.01, *DT_RANGE]),
        st.floats(*DT_RANGE),
        st.integers(1, 50).map(lambda n: n * 1e-3),
    ),
    v0=st.booleans(),
)
def test_no_nan_or_inf_ever(maneuver, law, weighting, gammas, hold, hard_limit, dt, v0):
    assume(maneuver["T_m"] / dt >= MIN_MANEUVER_STEPS)
    # FlexBase-v1's control_dt = 1 ms where dt is a multiple of it, else the law sampled at dt
    n = dt / 1e-3
    ctrl = {} if n >= 1 and abs(n - round(n)) <= 1e-9 * n else {"control_dt": None}
    env = FlexBaseEnv(
        maneuver=maneuver,
        law=law,
        weighting=weighting,
        duration_factor=1.0,
        hard_speed_limit_deg_s=hard_limit,
        dt=dt,
        defaults=V0_ENV_SETTINGS if v0 else None,
        **ctrl,
    )
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float32 and np.all(np.isfinite(obs))
    assert np.isfinite(info["baseline_mean_energy"]) and info["baseline_mean_energy"] > 0
    n = min(env.n_steps, MAX_STEPS)
    for k in range(n):
        g = gammas[(k // hold) % len(gammas)]
        obs, r, term, trunc, info = env.step(np.array([g], dtype=np.float64))
        assert np.all(np.isfinite(obs)), (k, obs)
        assert env.observation_space.contains(obs)
        assert np.isfinite(r), (k, r, info)
        for key in NUMERIC_INFO if info["termination_reason"] != "non_finite" else ():
            assert np.all(np.isfinite(info[key])), (k, key, info[key])
        assert 0.0 <= info["gamma"] <= 1.0
        assert info["termination_reason"] in REASONS
        assert term == (info["termination_reason"] != "")
        if term or trunc:
            assert not (term and trunc)
            assert trunc == (k + 1 == env.n_steps)
            break


bad_number = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([-1.0, 0.0, -0.0, 1e-300, 1e300, 2.0 * PAYLOAD_MAX]),
)


@st.composite
def any_maneuver(draw):
    """A maneuver mapping: each field plausible or hostile, each key possibly missing."""
    pose = draw(
        st.one_of(
            st.none(),
            st.none(),
            st.lists(
                st.one_of(st.sampled_from([0.0, 30.0, 75.0, 180.0]), st.floats(-400.0, 400.0)),
                min_size=3,
                max_size=3,
            ),
        )
    )
    m = {
        "payload_mass": draw(st.one_of(st.floats(0.0, PAYLOAD_MAX), bad_number)),
        "d_m": draw(
            st.lists(st.one_of(st.floats(-0.8, 0.8), st.floats(-4.5, 4.5)), min_size=2, max_size=2)
        ),
        "T_m": draw(st.one_of(st.floats(0.0, 6.0), bad_number)),
    }
    if pose is not None:
        m["robot_initial_deg"] = pose
    drop = draw(st.sampled_from([None, None, None, *sorted(m)]))
    m.pop(drop, None)
    return m


@settings(
    max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(maneuver=any_maneuver(), law=st.sampled_from(LAWS), gamma=st.floats(0.0, 1.0))
def test_any_maneuver_mapping_is_rejected_or_runs_finite(maneuver, law, gamma):
    try:
        env = FlexBaseEnv(maneuver=maneuver, law=law, duration_factor=1.0)
    except ConfigError:
        return
    assert set(maneuver) >= {"payload_mass", "d_m", "T_m"}
    assert 0.0 <= maneuver["payload_mass"] <= PAYLOAD_MAX and maneuver["T_m"] >= T_M_MIN
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    for _k in range(min(env.n_steps, 60)):
        obs, r, term, trunc, info = env.step([gamma])
        assert env.observation_space.contains(obs) and np.isfinite(r)
        assert info["termination_reason"] in REASONS
        if term or trunc:
            break
