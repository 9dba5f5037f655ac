"""The installed import names cannot collide with other distributions' top-level packages.

The repository's folders ``evaluate/``, ``train/``, ``supervisors/`` and ``configs/`` install as
``flexbase.evaluate`` ... (``[tool.setuptools.package-dir]``). Any environment may already hold
top-level packages of those names (Hugging Face's ``evaluate`` is common in ML set-ups): here
they are simulated by packages on ``PYTHONPATH`` that fail loudly when imported.
"""

from __future__ import annotations

import importlib
import os
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
BARE = ("evaluate", "train", "supervisors", "configs")


def _shadow_packages(root: Path) -> Path:
    for name in BARE:
        pkg = root / name
        pkg.mkdir(parents=True)
        (pkg / "__init__.py").write_text(
            f"raise ImportError('the foreign top-level package {name!r} was imported')\n"
        )
    return root


def test_every_module_imports_under_the_flexbase_namespace():
    import flexbase

    names = ["flexbase_env"]
    for sub in (
        "flexbase_env",
        "flexbase.supervisors",
        "flexbase.evaluate",
        "flexbase.train",
        "flexbase.configs",
    ):
        pkg = importlib.import_module(sub)
        names += [
            m.name
            for m in pkgutil.walk_packages(pkg.__path__, sub + ".")
            if not m.name.endswith("__main__")
        ]
    for name in names:
        importlib.import_module(name)
    assert flexbase.__version__
    for bare in BARE:  # nothing of ours was imported under a bare top-level name
        mod = sys.modules.get(bare)
        assert mod is None or not str(getattr(mod, "__file__", "") or "").startswith(str(REPO)), (
            bare
        )


def test_import_flexbase_env_pulls_in_neither_torch_nor_sb3():
    code = (
        "import sys, flexbase_env, gymnasium as gym; gym.make('FlexBase-v0');"
        "print(sorted(m for m in ('torch', 'stable_baselines3') if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=True
    )
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize("argv", [["flexbase", "--help"], ["flexbase-train", "--help"]])
def test_clis_start_beside_colliding_packages(tmp_path, argv):
    env = dict(os.environ, PYTHONPATH=str(_shadow_packages(tmp_path / "site")))
    exe = Path(sys.executable).with_name(argv[0])
    if not exe.exists():
        pytest.skip(f"console script {argv[0]} not installed next to {sys.executable}")
    proc = subprocess.run(
        [str(exe), *argv[1:]], capture_output=True, text=True, timeout=300, env=env, cwd=tmp_path
    )
    assert proc.returncode == 0, proc.stderr
    assert "usage" in proc.stdout.lower()


def test_evaluate_runs_beside_colliding_packages(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(_shadow_packages(tmp_path / "site")))
    exe = Path(sys.executable).with_name("flexbase")
    if not exe.exists():
        pytest.skip(f"console script flexbase not installed next to {sys.executable}")
    out = tmp_path / "out"
    proc = subprocess.run(
        [
            str(exe),
            "evaluate",
            "--supervisors",
            "fixed_0.5",
            "--maneuvers",
            "Y",
            "--jobs",
            "1",
            "--no-plots",
            "--no-progress",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=600,
        env=env,
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    assert "fixed_0.5" in proc.stdout
