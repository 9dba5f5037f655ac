"""``flexbase reproduce``: profiles, pose feasibility, spec keys and the mechanical verdicts."""

from __future__ import annotations

import numpy as np
import pytest
from flexbase.evaluate import reproduce as R

from flexbase_env.config import ConfigError
from flexbase_env.model import FlexBaseModel


def test_profiles_load_and_differ_only_by_documented_values():
    d, t = R.load_profile("defaults"), R.load_profile("thesis")
    assert dict(d.env) == {} and d.maneuver("T").payload_inertia == 0.0
    assert t.env["wrench_metric"] == "modal" and t.env["modal_mass"] == "structure"
    assert t.env["control_dt"] == pytest.approx(0.001)
    assert R.load_profile("thesis_coupled").env["modal_mass"] == "coupled"


def test_bad_profiles_are_config_errors(tmp_path):
    with pytest.raises(ConfigError, match="no such profile"):
        R.load_profile("nope")
    p = tmp_path / "bad.yaml"
    p.write_text("env: {wrench_metric: euclid}\n")
    with pytest.raises(ConfigError, match="wrench_metric"):
        R.load_profile(str(p))
    p.write_text("maneuvers: {Z: {payload_inertia: 1}}\n")
    with pytest.raises(ConfigError, match="T or Y"):
        R.load_profile(str(p))
    p.write_text("maneuvers: {T: {payload_inertia: -1}}\n")
    with pytest.raises(ConfigError, match="payload_inertia"):
        R.load_profile(str(p))


def test_model_override_changes_the_key_and_keeps_the_baseline_group():
    prof = R.load_profile("defaults")
    ss = R.SpecSet(prof, prof.model_config(base_nominal_deg=[50.0, -90.0]))
    ss.add(prof.maneuver("T"), "rw_de", "W1", "fixed_0.1")
    ref = R.SpecSet(prof)
    ref.add(prof.maneuver("T"), "rw_de", "W1", "fixed_0.1")
    a, b = list(ss.specs.values()), list(ref.specs.values())
    assert [s.law for s in a] == ["baseline", "rw_de"]
    assert a[0].group == a[1].group != b[0].group
    assert set(ss.specs) == {s.key for s in a} and not set(ss.specs) & set(ref.specs)
    assert a[1].model_config.base_nominal_deg == (50.0, -90.0)


def test_scan_poses_are_feasible_and_seeded():
    prof = R.load_profile("defaults")
    poses = R.scan_poses(2, 7, prof)
    assert poses == R.scan_poses(2, 7, prof)
    for p in poses:
        lo, hi = R.SCAN_THETA_DEG
        assert all(lo <= x <= hi for x in p["theta0_deg"])
        mdl = FlexBaseModel(prof.model_config(base_nominal_deg=p["base_deg"]), 0.0, p["theta0_deg"])
        assert (
            np.linalg.svd(mdl.robot_jacobian(mdl.theta_initial), compute_uv=False)[-1]
            >= R.SCAN_SIGMA_MIN
        )


def _row(man, law, w, sup, e=None, unstable=False, **kw):
    return {
        "maneuver": man,
        "law": law,
        "weighting": w,
        "supervisor": sup,
        "unstable": unstable,
        "Ef_integral_norm": None if unstable else e,
        **kw,
    }


def test_verdicts_are_mechanical():
    assert R._holds({"T": True, "Y": True}) == "reproduced"
    assert R._holds({"T": True, "Y": False}) == "partly"
    assert R._holds({"T": False}) == "not"
    assert R._holds({"T": None}) == "n/a"
    ix = R._index(
        [
            _row("T", "gpm", "W1", "fixed_1e-5", 0.999),
            _row("Y", "gpm", "W1", "fixed_1e-5", 1.05),
            _row("T", "rpa_de", "W1", "fixed_1e-5", unstable=True),
        ]
    )
    f = R.fixed_findings(ix)
    assert f["F1"][1] == {"T": True, "Y": False}
    assert f["F3"][1] == {"T": True}


def test_table6_points_inside_ranges():
    rows = [
        _row(
            "Y", "rw_de", "W1", "fuzzy_case1@135", 0.9, e_norm=0.8, CE_norm=2.0, peak_speed_norm=0.5
        ),
        _row(
            "Y", "rw_de", "W3", "fuzzy_case2@45", 0.9, e_norm=1.1, CE_norm=2.0, peak_speed_norm=0.5
        ),
        _row(
            "Y",
            "rw_de",
            "W1",
            "fuzzy_case3@90",
            unstable=True,
            e_norm=None,
            CE_norm=None,
            peak_speed_norm=None,
        ),
    ]
    pts, inside = R.table6_points(R._index(rows))
    assert len(pts) == 3 and inside == 1
