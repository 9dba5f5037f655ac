"""The env's edges: stepping after the end, degenerate and out-of-model maneuvers,
singular poses (rejected at reset; inside the kernel a singular state ends the episode as
``singular_jacobian``, never an exception), declared observation bounds, action types."""

from __future__ import annotations

import numpy as np
import pytest

from flexbase_env import ConfigError, simulator
from flexbase_env.config import load_env_config
from flexbase_env.dynamics import base_acceleration
from flexbase_env.env import MAX_EPISODE_STEPS, FlexBaseEnv
from flexbase_env.laws import LAWS, WEIGHTINGS
from flexbase_env.model import FlexBaseModel

T = {"name": "t", "payload_mass": 1133.98, "d_m": [-0.78, 0.15], "T_m": 3.0}


def _finish(env, gamma=0.5):
    while True:
        _o, _r, term, trunc, info = env.step([gamma])
        if term or trunc:
            return term, trunc, info


# ---------------------------------------------------------------------------- episode end
@pytest.mark.parametrize("subtract", [False, True])
def test_step_after_truncation_raises(subtract):
    env = FlexBaseEnv(maneuver="T", duration_factor=1.0, reward={"baseline_subtract": subtract})
    env.reset(seed=0)
    term, trunc, _ = _finish(env)
    assert trunc and not term
    with pytest.raises(RuntimeError, match=r"reset\(\)"):
        env.step([0.5])
    env.reset(seed=0)  # usable again after reset
    assert np.isfinite(env.step([0.5])[1])


def test_step_after_termination_raises():
    env = FlexBaseEnv(maneuver="T", law="rw_de")
    env.reset(seed=0)
    term, _trunc, info = _finish(env, gamma=0.0)  # γ = 0 on T is unstable (ends early)
    assert term and info["termination_reason"] == "joint_speed_limit"
    with pytest.raises(RuntimeError, match=r"reset\(\)"):
        env.step([0.5])


# ---------------------------------------------------------------------------- maneuvers
@pytest.mark.parametrize("missing", ["payload_mass", "d_m", "T_m"])
def test_maneuver_mapping_requires_fields(missing):
    m = {k: v for k, v in T.items() if k != missing}
    with pytest.raises(ConfigError, match=rf"maneuver\.{missing}: required"):
        FlexBaseEnv(maneuver=m)
    env = FlexBaseEnv(maneuver="T")
    with pytest.raises(ConfigError, match=rf"maneuver\.{missing}: required"):
        env.reset(options={"maneuver": m})
    with pytest.raises(ConfigError, match=r"maneuver\.payload_mass: required"):
        FlexBaseEnv(maneuver={})


@pytest.mark.parametrize(
    "key,value,allowed",
    [
        ("payload_mass", 1e9, "30000"),
        ("payload_mass", 30000.1, "30000"),
        ("T_m", 1e-4, "[0.1, 600.0]"),
        ("T_m", 0.05, "[0.1, 600.0]"),
        ("payload_inertia", 1e7, "5000000.0"),
    ],
)
def test_maneuver_fields_bounded(key, value, allowed):
    with pytest.raises(ConfigError, match=rf"maneuver\.{key}") as e:
        FlexBaseEnv(maneuver={**T, key: value})
    assert allowed in str(e.value)


def test_random_payload_range_bounded():
    with pytest.raises(ConfigError, match=r"random_maneuver\.payload_mass\[1\]"):
        FlexBaseEnv(maneuver="random", random_maneuver={"payload_mass": [0.0, 1e9]})


@pytest.mark.parametrize("value", [1e-9, 1e-5, 0.06, 1.0])
def test_dt_bounded(value):
    with pytest.raises(ConfigError, match=r"env\.dt.*\[0\.0001, 0\.05\]"):
        FlexBaseEnv(dt=value)


def test_episode_too_few_samples_rejected():
    # T_m = 0.1 s at Δt = 0.05 s: 2 samples of the command, 0-step-like episode
    with pytest.raises(ConfigError, match=r"T_m.*dt"):
        FlexBaseEnv(maneuver={**T, "T_m": 0.1}, dt=0.05)
    env = FlexBaseEnv(maneuver="T", dt=0.05)
    with pytest.raises(ConfigError, match=r"T_m.*dt"):
        env.reset(options={"maneuver": {**T, "T_m": 0.1}})


def test_episode_too_long_rejected_before_allocating():
    # 100 · 600 s at 1e-4 s would be 6e8 steps (86 GB of baseline history)
    with pytest.raises(ConfigError, match=r"steps") as e:
        FlexBaseEnv(maneuver={**T, "T_m": 600.0}, dt=1e-4, control_dt=None, duration_factor=100.0)
    assert str(MAX_EPISODE_STEPS) in str(e.value)


def test_out_of_reach_maneuver_rejected_with_distances():
    bad = {"payload_mass": 100, "d_m": [-3.0, 0.1], "T_m": 3}
    with pytest.raises(ConfigError, match=r"reach") as e:
        FlexBaseEnv(maneuver=bad)
    msg = str(e.value)
    assert "2.45" in msg and "2.00" in msg  # the farthest point of the path and the reach
    env = FlexBaseEnv(maneuver="T")
    with pytest.raises(ConfigError, match=r"reach"):
        env.reset(options={"maneuver": bad})


def test_out_of_reach_from_a_given_initial_pose():
    # from the stretched-out pose [0, 30, 30] any move away from the base leaves the reach
    far = {"payload_mass": 0.0, "d_m": [0.5, 0.0], "T_m": 3.0, "robot_initial_deg": [0, 30, 30]}
    with pytest.raises(ConfigError, match=r"reach"):
        FlexBaseEnv(maneuver=far)
    FlexBaseEnv(maneuver={**far, "d_m": [-0.5, 0.0]}).reset()  # towards the base: fine


# ---------------------------------------------------------------------------- singular poses
@pytest.mark.parametrize("pose", [[0, 0, 0], [30, 0, 0]])
def test_singular_initial_pose_rejected_at_reset(pose):
    m = {**T, "d_m": [-0.5, 0.0], "robot_initial_deg": pose}
    with pytest.raises(ConfigError, match=r"σ_min") as e:
        FlexBaseEnv(maneuver=m)
    assert "robot_initial_deg" in str(e.value)
    env = FlexBaseEnv(maneuver="T")
    with pytest.raises(ConfigError, match=r"σ_min"):
        env.reset(options={"maneuver": m})
    model = {"robot_initial_deg": pose}
    from flexbase_env.config import load_model_config, to_dict

    cfg = {**to_dict(load_model_config()), **model}
    with pytest.raises(ConfigError, match=r"σ_min"):
        FlexBaseEnv(maneuver="random", model=cfg).reset(seed=0)


@pytest.mark.parametrize("law", [law for law in LAWS if law != "baseline"])
@pytest.mark.parametrize("weighting", WEIGHTINGS)
def test_kernel_singular_state_ends_as_singular_jacobian(law, weighting):
    """The compiled step at an exactly singular pose (S = 0, SᵀWS = 0), even with the episode
    tolerance at 0: a status, not a ZeroDivisionError."""
    model = FlexBaseModel(payload_mass=1133.98, robot_initial_deg=[0.0, 0.0, 0.0])
    from flexbase_env.maneuver import named_maneuver

    prm = simulator.episode_params(
        model, named_maneuver("T"), load_env_config(law=law, weighting=weighting)
    )
    x = np.concatenate([model.reference_configuration, np.zeros(5)])
    diag = np.zeros(simulator.N_DIAG)
    st = simulator.step(prm, x, 0, 0.5, np.deg2rad(360.0), 0.0, diag)
    assert st == simulator.SINGULAR
    hist = np.zeros((10, simulator.N_DIAG))
    x = np.concatenate([model.reference_configuration, np.zeros(5)])
    k, st = simulator.run_episode(prm, x, 10, 0.5, np.inf, 0.0, hist)
    assert (k, st) == (1, simulator.SINGULAR)


def test_env_singular_state_mid_episode_terminates():
    env = FlexBaseEnv(maneuver="T", law="gpm", sigma_min_tol=0.0)
    env.reset(seed=0)
    env.step([0.5])
    env._x[2:5] = 0.0  # stretched out: σ_min(J) = 0
    env._x[7:10] = 0.0
    obs, r, term, trunc, info = env.step([0.5])
    assert term and not trunc and info["termination_reason"] == "singular_jacobian"
    assert np.all(np.isfinite(obs)) and np.isfinite(r)


def test_kernel_divisions_guarded_on_degenerate_parameters():
    """Parameter vectors the configs never build (a zero modal metric, so BᵀM⁻¹B = 0 while
    ‖B‖ > 0; zero control periods per step) give a status, not a ZeroDivisionError."""
    from flexbase_env.maneuver import named_maneuver
    from flexbase_env.params import P_NCTRL, P_WM, P_WMETRIC

    model = FlexBaseModel(payload_mass=1133.98)
    prm = simulator.episode_params(model, named_maneuver("T"), load_env_config(law="rw_de"))
    x0 = np.concatenate([model.reference_configuration, np.zeros(5)])
    bad = prm.copy()
    bad[P_WMETRIC] = 1.0
    bad[P_WM : P_WM + 4] = 0.0
    x, diag = x0.copy(), np.zeros(simulator.N_DIAG)
    assert simulator.step(bad, x, 0, 0.5, np.inf, 1e-3, diag) == simulator.OK
    assert np.all(np.isfinite(x))
    bad = prm.copy()
    bad[P_NCTRL] = 0.0
    x, diag = x0.copy(), np.zeros(simulator.N_DIAG)
    assert simulator.step(bad, x, 0, 0.5, np.inf, 1e-3, diag) == simulator.OK


def test_base_acceleration_guards_a_singular_base_mass_matrix():
    prm = FlexBaseModel().prm
    M = np.zeros((5, 5))
    pdd = np.empty(2)
    base_acceleration(prm, np.zeros(5), np.zeros(5), np.zeros(3), M, np.zeros(5), np.zeros(5), pdd)
    assert not np.any(np.isfinite(pdd))  # flagged non-finite (→ "non_finite"), no exception


# ---------------------------------------------------------------------------- spaces, actions
def test_observation_space_bounds_are_finite_and_hold():
    env = FlexBaseEnv(maneuver="T", law="rw_de")
    sp = env.observation_space
    assert np.all(np.isfinite(sp.low)) and np.all(np.isfinite(sp.high))
    obs, _ = env.reset(seed=0)
    assert sp.contains(obs)
    for g in [1.0] * 20 + [0.0] * 200:
        obs, _r, term, _t, _i = env.step([g])
        assert sp.contains(obs)
        if term:
            break
    assert term


@pytest.mark.parametrize(
    "bad", ["0.5", b"0.5", None, ["0.5"], [None], {"g": 0.5}, True, np.array(["0.5"])]
)
def test_non_numeric_action_rejected_by_type(bad):
    env = FlexBaseEnv()
    env.reset(seed=0)
    with pytest.raises(TypeError, match=r"action"):
        env.step(bad)
    assert np.isfinite(env.step([0.5])[1])  # still usable


def test_named_maneuver_resets_replay_the_same_episode_set_up():
    """Resets of a named maneuver reuse its set-up (read once per env): the same observations,
    parameters and lengths as a fresh env, also when switching maneuvers by options."""
    import numpy as np

    from flexbase_env.env import FlexBaseEnv

    env = FlexBaseEnv(maneuver="T")
    first = env.reset(seed=0)[0]
    env.prm[0] = -1.0  # the kernel parameters of one episode do not leak into the next
    for spec in ("Y", "T", "Y"):
        obs, info = env.reset(options={"maneuver": spec})
        fresh = FlexBaseEnv(maneuver=spec)
        ref, _ = fresh.reset(seed=0)
        np.testing.assert_array_equal(obs, ref)
        np.testing.assert_array_equal(env.prm, fresh.prm)
        assert info["maneuver"] == spec and env.n_steps == fresh.n_steps
    np.testing.assert_array_equal(env.reset()[0], first)
