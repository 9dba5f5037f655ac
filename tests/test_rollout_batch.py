"""rollout_batch (the batched kernel) against rollout of each env alone."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from flexbase.supervisors import FixedGamma, FuzzySupervisor

import flexbase_env  # noqa: F401
from flexbase_env.metrics import episode_metrics
from flexbase_env.rollout import rollout, rollout_batch

SHORT = {"name": "short", "payload_mass": 800.0, "d_m": [-0.5, 0.1], "T_m": 0.5}


def _same(a, b):
    ra, rb = a.arrays(), b.arrays()
    assert set(ra) == set(rb)
    for k in ra:
        assert ra[k].shape == rb[k].shape, k
        np.testing.assert_allclose(ra[k], rb[k], rtol=1e-12, atol=1e-12, err_msg=k)
    assert a.termination_reason == b.termination_reason
    assert a.dt == b.dt and a.T_m == b.T_m
    np.testing.assert_equal(episode_metrics(a).as_dict(), episode_metrics(b).as_dict())


def test_fuzzy_on_a_batch_equals_single_rollouts():
    maneuvers = ["T", "Y", SHORT, "random"]
    laws = ["rw_de", "mm1", "gpm", "rpa_de"]
    sup = FuzzySupervisor.from_case("case3")
    recs = rollout_batch(sup, 4, maneuver=maneuvers, law=laws, seed=5)
    for i, (m, law) in enumerate(zip(maneuvers, laws, strict=True)):
        env = gym.make("FlexBase-v1", maneuver=m, law=law)
        _same(recs[i], rollout(env, sup, seed=5 + i))


def test_per_env_fixed_gammas_with_unstable_runs():
    gammas = [1e-5, 1e-2, 0.1, 1.0]
    sups = [FixedGamma(g) for g in gammas]
    recs = rollout_batch(sups, 4, maneuver="T")
    assert recs[0].termination_reason and not recs[3].termination_reason  # ends differ
    assert len(recs[0].t) < len(recs[3].t)
    for g, rec in zip(gammas, recs, strict=True):
        _same(rec, rollout(gym.make("FlexBase-v1", maneuver="T"), FixedGamma(g)))
    with pytest.raises(ValueError, match="supervisor"):
        rollout_batch(sups[:2], 4)


def test_harness_batch_equals_one_by_one():
    """flexbase.evaluate.run.simulate_batch (what run_grid uses for fixed-γ and fuzzy runs) stores the
    same results as simulate of each spec."""
    from flexbase.evaluate import grid as G
    from flexbase.evaluate import run as R

    specs, _ = G.build_grid(
        ["fixed_1e-2", "fuzzy_case2", "fixed_1"], ["T", "Y"], ["rw_de", "gpm"], ["W1", "W3"], {}
    )
    batch = R.simulate_batch(specs)
    for spec, got in zip(specs, batch, strict=True):
        want = R.simulate(spec)
        assert got["key"] == want["key"]
        np.testing.assert_equal(got["metrics"], want["metrics"])
        np.testing.assert_equal(got["history"], want["history"])
    with pytest.raises(ValueError, match="supervisor type"):
        R.simulate_batch(
            [
                s
                for s in G.build_grid(["ppo"], ["T"], ["rw_de"], ["W1"], {})[0]
                if s.supervisor == "ppo"
            ]
        )
