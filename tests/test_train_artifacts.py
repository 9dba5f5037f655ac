"""Training folders are never corrupted: a resume continues the evaluation history
and the best score, ``evaluations.npz`` is appended, TensorBoard gets no duplicate steps; an
existing ``--out`` is refused without ``--resume``/``--overwrite``; clean errors (rc 2) for a
missing resume file and malformed YAML; the default config ships with the package."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from flexbase.train.cli import main  # noqa: E402
from flexbase.train.ppo import train  # noqa: E402
from test_train import tiny_config  # noqa: E402

REPO = Path(__file__).resolve().parent.parent


def _cfg(**over):
    return tiny_config(
        **{
            "n_envs": 1,
            "n_timesteps": 128,
            "eval": {"freq": 64, "n_random": 0, "seed": 99},
            "checkpoint_freq": 0,
            **over,
        }
    )


def _tb_steps(out: Path) -> list[int]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    steps = []
    for ev in sorted((out / "tb").rglob("events.out.tfevents.*")):
        acc = EventAccumulator(str(ev))
        acc.Reload()
        for tag in acc.Tags()["scalars"]:
            if tag == "eval/mean_reward":
                steps += [s.step for s in acc.Scalars(tag)]
    return steps


def test_resume_continues_evaluation_history_and_best(tmp_path):
    out = tmp_path / "run"
    train(_cfg(), out, progress=False)
    ev0 = np.load(out / "eval" / "evaluations.npz")
    best0 = float(np.max(ev0["results"].mean(axis=1)))
    best_bytes = (out / "best_model.zip").read_bytes()
    assert list(ev0["timesteps"]) == [64, 128]
    res = train(_cfg(n_timesteps=256), out, resume=out / "model.zip", progress=False)
    assert res["start_timesteps"] == 128
    ev = np.load(out / "eval" / "evaluations.npz")
    assert list(ev["timesteps"]) == [64, 128, 192, 256]  # appended, not restarted
    np.testing.assert_array_equal(ev["results"][:2], ev0["results"])
    means = ev["results"].mean(axis=1)
    if means[2:].max() <= best0:  # no later evaluation beat the old best: best_model untouched
        assert (out / "best_model.zip").read_bytes() == best_bytes
    else:
        assert (out / "best_model.zip").read_bytes() != best_bytes
    steps = _tb_steps(out)
    assert len(steps) == len(set(steps)) and sorted(steps) == [64, 128, 192, 256]


def test_resume_from_an_earlier_checkpoint_drops_the_abandoned_evaluations(tmp_path):
    out = tmp_path / "run"
    train(_cfg(n_timesteps=192, checkpoint_freq=64), out, progress=False)
    ckpt = out / "checkpoints" / "ppo_64_steps.zip"
    train(_cfg(n_timesteps=192, checkpoint_freq=64), out, resume=ckpt, progress=False)
    ev = np.load(out / "eval" / "evaluations.npz")
    assert list(ev["timesteps"]) == [64, 128, 192]
    steps = _tb_steps(out)
    assert len(steps) == len(set(steps)), steps


def test_existing_out_is_refused_without_resume_or_overwrite(tmp_path, capsys):
    cfg_path = tmp_path / "tiny.yaml"
    cfg_path.write_text(yaml.safe_dump(_cfg(eval={"freq": 0, "n_random": 0, "seed": 99})))
    out = tmp_path / "run"
    args = ["--config", str(cfg_path), "--out", str(out), "--no-progress"]
    assert main(args) == 0
    (out / "marker.txt").write_text("from the first run")
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()}
    capsys.readouterr()
    assert main(args) == 2
    err = capsys.readouterr().err
    assert str(out) in err and "--resume" in err and "--overwrite" in err
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()} == before
    with pytest.raises(FileExistsError):
        train(_cfg(), out, progress=False)
    assert main(args + ["--overwrite"]) == 0
    assert not (out / "marker.txt").exists() and (out / "model.zip").is_file()


def test_missing_resume_file_and_malformed_yaml_are_clean_errors(tmp_path, capsys):
    cfg_path = tmp_path / "tiny.yaml"
    cfg_path.write_text(yaml.safe_dump(_cfg()))
    out = tmp_path / "run"
    assert (
        main(
            [
                "--config",
                str(cfg_path),
                "--out",
                str(out),
                "--resume",
                "nosuch.zip",
                "--no-progress",
            ]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert "nosuch.zip" in err and "Traceback" not in err
    assert not out.exists()  # nothing written
    bad = tmp_path / "bad.yaml"
    bad.write_text("n_steps: [1, 2\nseed: 3\n")
    assert main(["--config", str(bad), "--out", str(tmp_path / "b"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "bad.yaml" in err and "Traceback" not in err
    for argv in (["--resume", "nosuch.zip"], ["--config", str(bad)]):
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "flexbase.train",
                "--out",
                str(tmp_path / "c"),
                "--no-progress",
                *argv,
            ],
            capture_output=True,
            text=True,
            cwd=tmp_path,
            timeout=120,
        )
        assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr


def test_default_config_found_outside_the_repository(tmp_path):
    from flexbase.train.cli import _resolve_config_path, build_parser

    os.chdir(tmp_path)
    try:
        path = _resolve_config_path(build_parser().parse_args([]).config)
        assert path.is_file(), path
        from flexbase.train.config import load_config

        assert load_config(path)["n_timesteps"] > 0
    finally:
        os.chdir(REPO)
