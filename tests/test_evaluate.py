"""The evaluation harness: a tiny grid writes the table, plots and resolved config; a rerun
skips finished runs; result files are written atomically; the study normalises by the
baseline; the evaluate YAML is validated."""

from __future__ import annotations

import csv
import dataclasses
import json

import numpy as np
import pytest
import yaml
from flexbase.evaluate import grid as G
from flexbase.evaluate import pool as P
from flexbase.evaluate import spec as S
from flexbase.evaluate import store
from flexbase.evaluate.cli import main
from flexbase.evaluate.config import load_evaluate_config, validate
from flexbase.evaluate.report import write_report
from flexbase.evaluate.study import run_study, study

from flexbase_env import config as config_mod
from flexbase_env.config import ConfigError

#: short episodes: T_m = 3 s, 1·T_m at Δt = 0.02 s → 150 steps
ENV = {"duration_factor": 1.0, "dt": 0.02}
SUPS = ["fixed_0.5", "fuzzy_case1"]


def tiny_specs():
    specs, skipped = G.build_grid(SUPS, ["T"], ["rw_de"], ["W1"], ENV)
    assert skipped == {}
    return specs


def test_tiny_grid_writes_table_plots_config_and_rerun_skips(tmp_path, spy):
    specs = tiny_specs()
    assert [s.supervisor for s in specs] == ["baseline", *SUPS]
    assert specs[0].law == "baseline" and specs[0].is_baseline
    g = P.run_grid(specs, tmp_path, jobs=1, progress=False)
    assert (g.executed, g.reused, g.failures) == (3, 0, {})
    assert len(spy) == 3
    assert len(list((tmp_path / "runs").glob("*.json"))) == 3

    rep = write_report(g.ok, tmp_path, {"maneuvers": ["T"], "env": ENV})
    with open(tmp_path / "metrics.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["supervisor"] for r in rows] == ["baseline", *SUPS]
    for col in (
        "maneuver",
        "law",
        "weighting",
        "supervisor",
        "unstable",
        "e_norm",
        "CE_norm",
        "peak_speed",
        "peak_speed_norm",
        "Ef_integral",
        "Ef_integral_norm",
        "Ef_peak_norm",
        "Ef_final_norm",
    ):
        assert col in rows[0], col
    assert float(rows[0]["Ef_integral_norm"]) == pytest.approx(1.0)
    assert float(rows[1]["Ef_integral_norm"]) != pytest.approx(1.0)
    md = (tmp_path / "metrics.md").read_text()
    assert "Ef_integral_norm" in md and "fuzzy_case1" in md and "peak_speed (deg/s)" in md
    png = tmp_path / "plots" / "T_rw_de_W1.png"
    assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert rep["paths"]["plots"] == [png]
    assert yaml.safe_load((tmp_path / "config.yaml").read_text())["env"] == ENV
    # histories for the plots are stored with each run
    res = json.loads(next((tmp_path / "runs").glob("*.json")).read_text())
    assert set(res["history"]) >= {"t", "E_f", "gamma", "max_speed_deg_s", "tracking_error"}
    assert len(res["history"]["t"]) == res["metrics"]["n_steps"] == 150

    # rerun: nothing simulated, same numbers
    spy.clear()
    g2 = P.run_grid(tiny_specs(), tmp_path, jobs=1, progress=False)
    assert (g2.executed, g2.reused) == (0, 3) and spy == []
    assert [r["metrics"] for r in g2.ok] == [r["metrics"] for r in g.ok]
    # an "interrupted" grid: one result missing → only that run is redone
    (tmp_path / "runs" / f"{specs[2].key}.json").unlink()
    g3 = P.run_grid(specs, tmp_path, jobs=1, progress=False)
    assert (g3.executed, g3.reused) == (1, 2) and [r.key for r in spy] == [specs[2].key]


def test_parallel_grid_matches_in_process(tmp_path):
    specs = tiny_specs()
    a = P.run_grid(specs, tmp_path / "a", jobs=1, progress=False)
    b = P.run_grid(specs, tmp_path / "b", jobs=2, progress=False)
    assert b.executed == 3 and not b.failures
    assert [r["metrics"] for r in a.ok] == [r["metrics"] for r in b.ok]


class _HalfWriter:
    """A file whose write() puts half the text on disk, then fails (disk full midway)."""

    def __init__(self, fh):
        self.fh = fh

    def write(self, text):
        self.fh.write(text[: len(text) // 2])
        self.fh.flush()
        raise OSError("disk full (simulated)")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.fh.close()
        return False


def test_result_written_atomically(tmp_path, monkeypatch):
    specs = tiny_specs()[:2]
    real_fdopen = config_mod.os.fdopen  # the atomic writer of store.write_json_atomic
    monkeypatch.setattr(
        config_mod.os, "fdopen", lambda fd, *a, **k: _HalfWriter(real_fdopen(fd, *a, **k))
    )
    g = P.run_grid(specs, tmp_path, jobs=1, progress=False)
    assert g.executed == 0 and len(g.failures) == 2
    assert "disk full" in next(iter(g.failures.values()))
    assert list((tmp_path / "runs").iterdir()) == []  # no result file, no partial temp file
    monkeypatch.undo()
    g2 = P.run_grid(specs, tmp_path, jobs=1, progress=False)
    assert g2.executed == 2 and not g2.failures
    assert all(store.load_result(store.result_path(tmp_path / "runs", s.key)) for s in specs)


def test_atomic_write_keeps_old_file_on_failure(tmp_path, monkeypatch):
    p = tmp_path / "r.json"
    store.write_json_atomic(p, {"a": 1})

    def boom(*a, **k):
        raise RuntimeError("boom")

    monkeypatch.setattr(store.json, "dumps", boom)
    with pytest.raises(RuntimeError):
        store.write_json_atomic(p, {"a": 2})
    assert json.loads(p.read_text()) == {"a": 1}
    assert [x.name for x in tmp_path.iterdir()] == ["r.json"]


def test_spec_key_stable_and_sensitive():
    t = {"name": "T", "payload_mass": 1133.98, "d_m": [-0.78, 0.15], "T_m": 3.0}
    k = lambda man="T", env=ENV, sup="fixed_0.5", law="rw_de": S.resolve_spec(  # noqa: E731
        sup, man, law, "W1", env
    )
    a, b = k(), k()
    assert isinstance(a, S.RunSpec) and a == b
    assert a.key == b.key and len(a.key) == 20
    assert k(man=t).key == a.key  # T given as data = named T
    assert k(man=dict(t, T_m=3.1)).key != a.key  # maneuver numbers enter the key
    assert k(env={"duration_factor": 1.0, "dt": 0.01}).key != a.key  # so do overrides
    assert k(sup="fixed_0.25").key != a.key
    # same group (→ same baseline) for every supervisor and law of a maneuver
    assert k(sup="fuzzy_case1").group == k(law="gpm").group == a.group
    assert k(env={"dt": 0.02}).group != a.group
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.law = "gpm"
    d = a.as_dict()
    assert d["key"] == a.key and d["maneuver"]["T_m"] == 3.0 and json.loads(json.dumps(d)) == d
    with pytest.raises(ConfigError, match="grid axes"):
        k(env={"law": "gpm"})


def test_random_maneuvers_seeded_and_prefix_stable():
    from flexbase_env.maneuver import resolve_maneuvers

    m3 = resolve_maneuvers(["random:3"], seed=2026)
    assert [m.name for m in m3] == ["random_01", "random_02", "random_03"]
    assert resolve_maneuvers(["random:2"], seed=2026) == m3[:2]
    assert resolve_maneuvers(["random:3"], seed=2026) == m3
    assert resolve_maneuvers(["random:3"], seed=7) != m3
    assert len({m.d_m for m in m3}) == 3
    with pytest.raises(ConfigError):
        resolve_maneuvers(["random:x"])
    with pytest.raises(ConfigError):
        resolve_maneuvers(["Z"])


def test_missing_ppo_policy_is_skipped_with_warning(tmp_path, monkeypatch):
    import flexbase.supervisors.registry as R

    real = R.load_supervisor_config
    monkeypatch.setattr(
        R,
        "load_supervisor_config",
        lambda name: (
            {"type": "ppo", "path": str(tmp_path / "no_such_policy")}
            if name == "ppo_missing"
            else real(name)
        ),
    )
    msgs = []
    specs, skipped = G.build_grid(["fixed_0.5", "ppo_missing"], ["T"], env=ENV, warn=msgs.append)
    assert list(skipped) == ["ppo_missing"]
    assert len(msgs) == 1 and "ppo_missing" in msgs[0] and "not found" in msgs[0]
    assert [s.supervisor for s in specs] == ["baseline", "fixed_0.5"]


def test_study_reduced_set_normalised_by_baseline(tmp_path):
    rows, g = study(
        tmp_path,
        jobs=1,
        maneuvers=("T",),
        laws=("rw_de", "gpm"),
        weightings=("W1",),
        gammas=(0.5, 1.0),
        env=ENV,
    )
    assert g.executed == 5
    assert [(r["law"], r["gamma"]) for r in rows] == [
        ("baseline", 0.0),
        ("rw_de", 0.5),
        ("rw_de", 1.0),
        ("gpm", 0.5),
        ("gpm", 1.0),
    ]
    base = rows[0]
    for k in (
        "e_norm",
        "CE_norm",
        "peak_speed_norm",
        "Ef_integral_norm",
        "Ef_peak_norm",
        "Ef_final_norm",
    ):
        assert base[k] == pytest.approx(1.0), k
    assert rows[1]["Ef_integral_norm"] == pytest.approx(
        rows[1]["Ef_integral"] / base["Ef_integral"]
    )
    # γ = 1: every law reduces to u_SRM (thesis), so GPM and RW-DE coincide
    assert rows[2]["Ef_integral"] == pytest.approx(rows[4]["Ef_integral"], rel=1e-6)
    md = (tmp_path / "study.md").read_text()
    assert "γ=0.5" in md and "rw_de" in md
    assert (tmp_path / "study.csv").is_file()
    # the benchmark entry point: no out_dir → nothing reused, nothing left behind
    rows2 = run_study(
        None, jobs=1, maneuvers=("T",), laws=("rw_de",), weightings=("W1",), gammas=(0.5,), env=ENV
    )
    assert [r["Ef_integral"] for r in rows2] == [rows[0]["Ef_integral"], rows[1]["Ef_integral"]]


def _write(path, text):
    path.write_text(text)
    return path


def test_evaluate_config_validation(tmp_path):
    cfg = load_evaluate_config()
    assert cfg.maneuvers == ("T", "Y") and cfg.laws == ("rw_de",) and cfg.weightings == ("W1",)
    assert {"fixed_1e-5", "fixed_1e-2", "fixed_5e-2", "fuzzy_case1", "fuzzy_case4", "ppo"} <= set(
        cfg.supervisors
    )
    with pytest.raises(ConfigError, match=r"unknown key\(s\) \['supervisor'\].*allowed keys"):
        validate({"supervisor": ["fixed_0.5"]})
    with pytest.raises(ConfigError, match="laws"):
        validate({"laws": ["rw_dee"]})
    with pytest.raises(ConfigError, match="weightings"):
        validate({"weightings": ["W4"]})
    with pytest.raises(ConfigError, match="dtt"):
        validate({"env": {"dtt": 0.01}})
    with pytest.raises(ConfigError, match="env.dt"):
        validate({"env": {"dt": -1}})
    with pytest.raises(ConfigError, match="supervisors"):
        validate({"supervisors": ["no_such_supervisor"]})
    with pytest.raises(ConfigError, match=r"supervisors\[1\].*no such YAML file or run directory"):
        validate({"supervisors": ["fixed_0.5", "runs/no_such_run"]})
    with pytest.raises(ConfigError, match=r"supervisors\[0\].*gamma"):
        validate({"supervisors": [str(_write(tmp_path / "bad.yaml", "type: fixed\ngamma: 2\n"))]})
    with pytest.raises(ConfigError, match="jobs"):
        validate({"jobs": 0})
    with pytest.raises(ConfigError, match="maneuvers"):
        validate({"maneuvers": "T"})


def test_cli_evaluate_end_to_end(tmp_path, capsys):
    out = tmp_path / "out"
    cfg = tmp_path / "eval.yaml"
    cfg.write_text(
        yaml.safe_dump(
            {
                "supervisors": ["fixed_0.5"],
                "maneuvers": ["T"],
                "env": ENV,
                "out": str(out),
                "jobs": 1,
                "progress": False,
            }
        )
    )
    assert main(["evaluate", "--config", str(cfg)]) == 0
    text = capsys.readouterr().out
    assert "fixed_0.5" in text and "Ef_integral_norm" in text and str(out / "plots") in text
    for f in ("metrics.csv", "metrics.md", "config.yaml", "plots/T_rw_de_W1.png"):
        assert (out / f).is_file(), f
    conf = yaml.safe_load((out / "config.yaml").read_text())
    assert conf["maneuvers"][0]["T_m"] == 3.0 and conf["env_overrides"] == ENV
    assert main(["evaluate", "--config", str(cfg)]) == 0
    assert "0 simulated, 2 reused" in capsys.readouterr().out
    assert main(["evaluate", "--config", str(cfg), "--goal", "fixed_0.5"]) == 0
    assert "Goal check of 'fixed_0.5'" in capsys.readouterr().out and (out / "goal.md").is_file()
    bad = tmp_path / "bad.yaml"
    bad.write_text("supervisorz: [fixed_0.5]\n")
    assert main(["evaluate", "--config", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "supervisorz" in err and "allowed keys" in err


def test_goal_check_over_harness_rows(tmp_path):
    """The goal check reads the harness rows: per maneuver the candidate against the best
    qualified competitor of each type, recomputed here from the metric rows."""
    from flexbase.evaluate.goal import goal_check
    from flexbase.evaluate.report import metric_rows

    sups = ["fixed_0.5", "fixed_1e-5", "fixed_1.0", "fuzzy_case1"]
    specs, _ = G.build_grid(sups, ["T", "random:2"], env=ENV)
    g = P.run_grid(specs, tmp_path, jobs=1, progress=False)
    rows = [r for r in metric_rows(g.ok) if r["law"] != "baseline"]
    rep = goal_check(g.ok, "fixed_0.5")
    (grp,) = rep["groups"]
    assert [o["maneuver"] for o in grp["rows"]] == ["T", "random_01", "random_02"]
    for o in grp["rows"]:
        mine = [r for r in rows if r["maneuver"] == o["maneuver"]]
        q = {
            r["supervisor"]: r["Ef_integral"]
            for r in mine
            if not r["unstable"] and r["peak_speed"] < 135.0 and r["supervisor"] != "fixed_0.5"
        }
        fixed_q = {k: v for k, v in q.items() if k.startswith("fixed")}
        assert o["best"]["fixed"][1] == (min(fixed_q, key=fixed_q.get) if fixed_q else None)
        assert o["best"]["fuzzy"][1] == ("fuzzy_case1" if "fuzzy_case1" in q else None)
        cand = next(r for r in mine if r["supervisor"] == "fixed_0.5")
        assert o["win"] == (
            not cand["unstable"]
            and cand["peak_speed"] < 135.0
            and cand["Ef_integral"] < min(q.values(), default=float("inf"))
        )
    # γ = 1e-5 goes unstable on T (README), so it never qualifies there
    t = grp["rows"][0]
    assert next(r for r in rows if r["maneuver"] == "T" and r["supervisor"] == "fixed_1e-5")[
        "unstable"
    ]
    assert t["best"]["fixed"][1] != "fixed_1e-5"
    rnd = grp["random"]
    assert rnd["n"] == 2 and rnd["wins"] == sum(o["win"] for o in grp["rows"][1:])
    assert "fixed_1e-5" not in rnd["sums"] or all(
        not r["unstable"] for r in rows if r["supervisor"] == "fixed_1e-5" and r["maneuver"] != "T"
    )
    assert (
        "Goal check of 'fixed_0.5'" in rep["markdown"]
        and "Random set (2 maneuvers)" in rep["markdown"]
    )
    with pytest.raises(ValueError, match="not among the results"):
        goal_check(g.ok, "ppo")


def test_goal_check_oracle_is_a_reference_not_a_competitor(tmp_path):
    """An oracle in the grid is never the best competitor; its share is recomputed from the rows."""
    from flexbase.evaluate.goal import goal_check
    from flexbase.evaluate.report import metric_rows

    spec = tmp_path / "oracle_small.yaml"
    spec.write_text(
        f"type: oracle\nsegments: 3\nbudget: 16\npopsize: 8\ncache_dir: {tmp_path / 'cache'}\n"
    )
    specs, _ = G.build_grid(["fixed_0.5", "fixed_1.0", str(spec)], ["T", "random:1"], env=ENV)
    g = P.run_grid(specs, tmp_path / "runs", jobs=1, progress=False)
    rows = {
        r["supervisor"]: r
        for r in metric_rows(g.ok)
        if r["law"] != "baseline" and r["maneuver"] == "T"
    }
    (grp,) = goal_check(g.ok, "fixed_0.5")["groups"]
    o = grp["rows"][0]
    assert o["maneuver"] == "T" and grp["random"]["best_other_sum"][0] == "fixed_1.0"
    orc, best = rows["oracle_small"], rows["fixed_1.0"]
    assert o["best"]["fixed"][1] == "fixed_1.0" and "other" not in o["best"]
    assert orc["Ef_integral"] <= best["Ef_integral"]  # seeded with the fixed grid's best
    assert o["oracle"] == orc["Ef_integral"]
    want = (best["Ef_integral"] - rows["fixed_0.5"]["Ef_integral"]) / (
        best["Ef_integral"] - orc["Ef_integral"]
    )
    assert o["oracle_share"] == pytest.approx(want)
    shares = [r["oracle_share"] for r in grp["rows"] if r["oracle_share"] == r["oracle_share"]]
    assert grp["all"]["mean_oracle_share"] == pytest.approx(sum(shares) / len(shares))
    # the aggregate reading: the summed reductions in J·s
    shared = [r for r in grp["rows"] if r["oracle_share"] == r["oracle_share"]]
    gained = sum(r["best_other"] - r["candidate"]["Ef_integral"] for r in shared)
    possible = sum(r["best_other"] - r["oracle"] for r in shared)
    assert grp["all"]["aggregate_oracle_share"] == pytest.approx(gained / possible)
    assert grp["all"]["median_oracle_share"] == pytest.approx(float(np.median(shares)))
