"""Numba's cache is keyed to the kernel sources (flexbase_env/_numba_cache.py): an edit of a
callee's module is seen by a cached caller. Without the key, numba reuses the cached
``laws.redundancy_law`` after an edit of ``kinematics.null_space`` (its own file unchanged)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import flexbase_env
from flexbase_env import _numba_cache

REPO = Path(__file__).resolve().parent.parent

PROBE = """
import json
import numpy as np
import flexbase_env
from flexbase_env import laws, simulator
from flexbase_env.config import load_env_config
from flexbase_env.maneuver import named_maneuver
from flexbase_env.model import FlexBaseModel

m = FlexBaseModel(payload_mass=0.0)
prm = simulator.episode_params(m, named_maneuver("T"), load_env_config(law="rw_de"))
q = np.array([1.0, -1.7, 0.1, 1.2, 1.3])
qd = np.array([0.01, -0.02, 0.3, -0.2, 0.1])
out = np.zeros(laws.N_LAW_OUT)
laws.redundancy_law(prm, q, qd, m.mass_matrix(q), m.bias_forces(q, qd), np.array([0.1, -0.05]),
                    0.3, laws.law_id("rw_de"), laws.weighting_id("W1"), out)
print(json.dumps({"out": out.tolist(), "cache": str(flexbase_env.NUMBA_CACHE_DIR),
                  "module": flexbase_env.__file__}))
"""


def _probe(root: Path, cache: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(root), NUMBA_CACHE_DIR=str(cache))
    res = subprocess.run(
        [sys.executable, "-c", PROBE],
        cwd=root,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout.strip().splitlines()[-1])


def test_kernel_sources_are_the_njit_modules_and_their_imports():
    names = {p.name for p in _numba_cache.kernel_modules()}
    assert {
        "dynamics.py",
        "kinematics.py",
        "laws.py",
        "simulator.py",
        "params.py",
        "observation.py",
    } <= names
    assert not names & {"env.py", "render.py", "metrics.py", "rollout.py", "_numba_cache.py"}
    assert flexbase_env.NUMBA_CACHE_DIR.name.endswith(_numba_cache.source_hash())


def test_editing_a_callee_module_recompiles_the_cached_caller(tmp_path):
    root = tmp_path / "copy"
    root.mkdir()
    for pkg in ("flexbase_env",):  # flexbase.configs: the installed one
        shutil.copytree(REPO / pkg, root / pkg, ignore=shutil.ignore_patterns("__pycache__"))
    cache = tmp_path / "numba_cache"
    first = _probe(root, cache)
    assert first["module"].startswith(str(root))  # the copy is the package that ran
    assert list(Path(first["cache"]).rglob("laws.redundancy_law-*.nbi"))  # the caller was cached
    kin = root / "flexbase_env" / "kinematics.py"
    src = kin.read_text()
    line = "    s0 = j01 * j12 - j02 * j11\n"  # in null_space_terms, inlined into null_space
    assert src.count(line) == 1
    kin.write_text(src.replace(line, "    s0 = -(j01 * j12 - j02 * j11)\n"))
    second = _probe(root, cache)
    assert second["cache"] != first["cache"]
    assert second["out"] != first["out"]  # the edited null space reached the cached law
