"""Episode metrics (eqs. 123–125) on a hand-made record, and the baseline normalisation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexbase_env.metrics import NORMALISED, EpisodeRecord, episode_metrics, normalise

DT = 0.1
ENERGY = [1.0, 4.0, 2.0, 3.0]  # J
ERROR = [0.1, 0.2, 0.3, 0.4]  # m
TAU = [[1.0, 2.0, 2.0], [0.0, 0.0, 3.0], [1.0, 1.0, 1.0], [2.0, 0.0, 0.0]]  # τᵀτ = 9, 9, 3, 4
THETAD = [[0.1, 0.0, 0.0], [0.0, -np.pi / 2, 0.2], [0.3, 0.0, 0.0], [0.0, 0.0, 0.5]]  # rad/s


def make_record(reasons=("", "", "", ""), T_m=None) -> EpisodeRecord:
    rec = EpisodeRecord(dt=DT, T_m=T_m)
    for k in range(4):
        rec.append(
            {
                "t": DT * (k + 1),
                "base_energy": ENERGY[k],
                "tracking_error": ERROR[k],
                "tau": np.array(TAU[k]),
                "qd": np.concatenate([[0.01, -0.02], THETAD[k]]),  # base rates must not count
                "gamma": 0.5,
                "B_norm": 1.0,
                "sigma_min_J": 0.5,
                "termination_reason": reasons[k],
            }
        )
    return rec


def test_hand_computed_metrics_stable():
    m = episode_metrics(make_record())
    assert m.e == pytest.approx(0.25)  # mean RSS error (0.1+0.2+0.3+0.4)/4
    assert m.CE == pytest.approx((9 + 9 + 3 + 4) / 4)  # mean τᵀτ
    assert m.peak_speed == pytest.approx(90.0)  # |−π/2| rad/s in deg/s
    assert m.Ef_peak == pytest.approx(4.0)
    assert m.Ef_final == pytest.approx(3.0)
    assert m.Ef_integral == pytest.approx((1 + 4 + 2 + 3) * DT)  # Σ E_f Δt, J·s
    assert m.Ef_mean == pytest.approx(2.5)
    assert m.unstable is False
    assert math.isnan(m.t_unstable)
    assert m.n_steps == 4
    assert m.termination_reason == ""


def test_control_effort_is_over_the_maneuver():
    """Eq. (125): CE is the mean τᵀτ over [0, T_m]; rows 0, 1 start at 0 and 0.1 s < T_m = 0.2 s."""
    m = episode_metrics(make_record(T_m=0.2))
    assert m.CE == pytest.approx((9 + 9) / 2)
    assert m.CE_episode == pytest.approx((9 + 9 + 3 + 4) / 4)
    assert episode_metrics(make_record(T_m=0.25)).CE == pytest.approx((9 + 9 + 3) / 3)


def test_instability_flag_and_time():
    m = episode_metrics(make_record(("", "", "", "joint_speed_limit")))
    assert m.unstable is True
    assert m.t_unstable == pytest.approx(0.4)
    assert m.termination_reason == "joint_speed_limit"


def test_empty_record_rejected():
    with pytest.raises(ValueError):
        episode_metrics(EpisodeRecord(dt=DT))


def test_normalise_divides_by_baseline():
    m = episode_metrics(make_record())
    base_rec = make_record()
    base_rec.base_energy = [2 * x for x in ENERGY]
    base_rec.tracking_error = [4 * x for x in ERROR]
    base = episode_metrics(base_rec)
    n = normalise(m, base)
    assert set(n) == {f"{k}_norm" for k in NORMALISED}
    assert n["Ef_integral_norm"] == pytest.approx(0.5)
    assert n["Ef_peak_norm"] == pytest.approx(0.5)
    assert n["Ef_final_norm"] == pytest.approx(0.5)
    assert n["e_norm"] == pytest.approx(0.25)
    assert n["CE_norm"] == pytest.approx(1.0)
    assert n["peak_speed_norm"] == pytest.approx(1.0)
    assert all(v == pytest.approx(1.0) for v in normalise(base, base).values())


def test_normalise_zero_baseline_is_nan():
    m = episode_metrics(make_record())
    rec = make_record()
    rec.base_energy = [0.0] * 4
    n = normalise(m, episode_metrics(rec))
    assert math.isnan(n["Ef_integral_norm"])
    assert n["e_norm"] == pytest.approx(1.0)
