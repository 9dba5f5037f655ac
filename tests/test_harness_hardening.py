"""The harness under hostile use: cached run JSONs are checked against the requested
spec and version (recomputed on any mismatch); workers exit when the parent dies; the output
folder shows only this run's products; an unwritable --out and bad supervisor names are refused
before any run; random:N shows progress while it is resolved."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
import yaml
from flexbase.evaluate import grid as G
from flexbase.evaluate import pool as P
from flexbase.evaluate.cli import main
from flexbase.evaluate.report import write_report
from flexbase.evaluate.store import result_path

ENV = {"duration_factor": 1.0, "dt": 0.02}
REPO = Path(__file__).resolve().parents[1]


# ---------------------------------------------------------------------------- cache validation
def test_cached_json_with_another_spec_or_version_is_recomputed(tmp_path, spy):
    specs, _ = G.build_grid(["fixed_0.5", "fixed_1.0"], ["T"], ["rw_de"], ["W1"], ENV)
    P.run_grid(specs, tmp_path, jobs=1, progress=False)
    runs = tmp_path / "runs"
    a, b = (result_path(runs, s.key) for s in specs[1:])
    b.write_bytes(a.read_bytes())  # one supervisor's file copied over the other's
    spy.clear()
    g = P.run_grid(specs, tmp_path, jobs=1, progress=False)
    assert [r.supervisor for r in spy] == ["fixed_1.0"] and g.executed == 1 and g.reused == 2
    assert [r["spec"]["supervisor"] for r in g.results] == ["baseline", "fixed_0.5", "fixed_1.0"]
    # a hollow file, and one from another result version
    b.write_text(json.dumps({"metrics": {}, "spec": {}}))
    data = json.loads(a.read_text())
    data["spec"]["version"] = data["spec"]["version"] - 1
    a.write_text(json.dumps(data))
    spy.clear()
    g = P.run_grid(specs, tmp_path, jobs=1, progress=False)
    assert sorted(r.supervisor for r in spy) == ["fixed_0.5", "fixed_1.0"]
    write_report(g.ok, tmp_path, {}, plots=False)  # no KeyError


# ---------------------------------------------------------------------------- workers
def _children(pid: int) -> list[int]:
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(d.name))
    return out


def _alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc (Linux)")
def test_workers_exit_when_the_parent_is_killed(tmp_path):
    script = tmp_path / "parent.py"
    script.write_text(
        textwrap.dedent(f"""
        from flexbase.evaluate import grid as G, pool as P
        if __name__ == "__main__":  # spawned workers re-import this file
            specs, _ = G.build_grid(["fixed_0.5", "fixed_1.0"], ["T", "Y", "random:10"],
                                    ["rw_de", "mm1"], ["W1", "W2"], {{"duration_factor": 2.0}})
            while True:  # the workers are busy when the parent is killed
                P.run_grid(specs, {str(tmp_path / "out")!r}, jobs=2, progress=False, rerun=True)
    """)
    )
    parent = subprocess.Popen([sys.executable, str(script)], cwd=REPO)
    try:
        deadline = time.monotonic() + 90
        kids: list[int] = []
        while time.monotonic() < deadline and parent.poll() is None:
            kids = _children(parent.pid)
            if len(kids) >= 2 and any((tmp_path / "out" / "runs").glob("*.json")):
                break  # the workers (+ the resource tracker) are up and running
            time.sleep(0.2)
        assert parent.poll() is None and len(kids) >= 2, "workers did not start"
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait()
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and any(_alive(k) for k in kids):
            time.sleep(0.2)
        left = [k for k in kids if _alive(k)]
        assert not left, f"processes left behind after the parent died: {left}"
    finally:
        if parent.poll() is None:
            parent.kill()


# ---------------------------------------------------------------------------- output folder
def _cfg(tmp_path, out, **kw):
    cfg = tmp_path / "eval.yaml"
    cfg.write_text(
        yaml.safe_dump(
            {
                "supervisors": ["fixed_0.5"],
                "env": ENV,
                "out": str(out),
                "jobs": 1,
                "progress": False,
                **kw,
            }
        )
    )
    return str(cfg)


def test_reused_out_shows_only_this_runs_products(tmp_path):
    out = tmp_path / "out"
    assert (
        main(
            [
                "evaluate",
                "--config",
                _cfg(tmp_path, out),
                "--maneuvers",
                "T",
                "Y",
                "random:1",
                "--goal",
                "fixed_0.5",
            ]
        )
        == 0
    )
    assert (out / "plots" / "Y_rw_de_W1.png").is_file() and (out / "random_aggregate.md").is_file()
    n_runs = len(list((out / "runs").glob("*.json")))
    assert main(["evaluate", "--config", _cfg(tmp_path, out), "--maneuvers", "T"]) == 0
    assert sorted(p.name for p in (out / "plots").iterdir()) == ["T_rw_de_W1.png"]
    for stale in ("random_aggregate.md", "random_aggregate.csv", "goal.md"):
        assert not (out / stale).exists(), stale
    assert len(list((out / "runs").glob("*.json"))) == n_runs  # runs stay cached
    assert (
        main(["evaluate", "--config", _cfg(tmp_path, out), "--maneuvers", "T", "--no-plots"]) == 0
    )
    assert not (out / "plots").exists() or not any((out / "plots").iterdir())


# ---------------------------------------------------------------------------- up-front checks
def test_unwritable_out_is_refused_before_any_run(tmp_path, spy, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    out = blocker / "out"
    assert main(["evaluate", "--config", _cfg(tmp_path, out), "--maneuvers", "T"]) == 2
    err = capsys.readouterr().err
    assert str(out) in err and "Traceback" not in err and spy == []


def test_read_only_out_is_refused_before_any_run(tmp_path, spy):
    ro = tmp_path / "ro"
    ro.mkdir()
    os.chmod(ro, 0o500)
    try:
        if os.access(ro, os.W_OK):  # root ignores the mode; the file case above still holds
            pytest.skip("running as root: a read-only mode does not stop writes")
        assert main(["evaluate", "--config", _cfg(tmp_path, ro), "--maneuvers", "T"]) == 2
        assert spy == []
    finally:
        os.chmod(ro, 0o700)


@pytest.mark.parametrize("bad", ["fixed_5", "fixed_-0.1", "fixed_nan", "fixed_inf", "fixed_x"])
def test_bad_fixed_supervisor_names_are_refused_before_any_run(tmp_path, spy, capsys, bad):
    out = tmp_path / "out"
    assert (
        main(
            [
                "evaluate",
                "--config",
                _cfg(tmp_path, out),
                "--maneuvers",
                "T",
                "--supervisors",
                "fixed_0.5",
                bad,
            ]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert bad in err and spy == [] and not (out / "runs").exists()


def test_random_n_shows_progress_while_resolving(tmp_path, capsys):
    from flexbase_env.maneuver import resolve_maneuvers

    seen = []
    mans = resolve_maneuvers(["T", "random:30"], progress=seen.append)
    assert len(mans) == 31 and seen and seen[-1] == 30
    out = tmp_path / "out"
    assert (
        main(
            [
                "evaluate",
                "--config",
                _cfg(tmp_path, out, progress=True),
                "--maneuvers",
                "random:2",
                "--laws",
                "rw_de",
                "--no-plots",
            ]
        )
        == 0
    )
    assert "maneuvers" in capsys.readouterr().err  # the resolving progress bar
