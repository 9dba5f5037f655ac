"""Benchmark of ``FlexBase-v1`` and ``FlexBase-v0``. A script that prints numbers, not a test::

    python benchmarks/bench_env.py [--steps 10000] [--repeats 5] [--no-study]

Prints, measured in one run on this machine:

1. env steps per second through ``gymnasium.make`` (default arguments, wrappers included, a
   fixed action, resets counted in the timed loop) of ``FlexBase-v1`` and ``FlexBase-v0`` (fixed γ = 0.5), of
   ``Pendulum-v1`` and of MuJoCo ``Reacher-v5`` (when ``mujoco`` is importable); best and median
   over the repeats (interleaved across the envs, so that the machine's load affects all alike),
   and the ratios FlexBase/Reacher and FlexBase/Pendulum per version;
2. steps per second of the raw compiled kernel, :func:`flexbase_env.simulator.run_episode`
   (whole episodes at fixed γ, no Python per step), for the v1 and the v0 settings;
3. the wall time of the full fixed-weight study (baseline + 4 laws × 10 γ × 3 W × 2 maneuvers),
   ``flexbase.evaluate.study.run_study(out_dir=None, jobs=None)``, in a fresh interpreter so that start-up
   and the loading of numba's cache are counted ("study: not available" if it is not importable).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import time

import numpy as np


class _Timed:
    """One env made through ``gymnasium.make`` and stepped with a fixed action."""

    def __init__(self, env_id: str, action, warmup: int, **kwargs) -> None:
        import gymnasium as gym

        self.env = gym.make(env_id, **kwargs)
        space = self.env.action_space
        self.action = np.asarray(action, dtype=space.dtype).reshape(space.shape)
        self.env.reset(seed=0)
        self.loop(warmup)  # compilation, caches, baseline normalisation
        self.rates: list[float] = []

    def loop(self, steps: int) -> float:
        env, action = self.env, self.action
        t0 = time.perf_counter()
        for _ in range(steps):
            _, _, term, trunc, _ = env.step(action)
            if term or trunc:
                env.reset()
        return steps / (time.perf_counter() - t0)


def env_steps_per_second(envs: dict, steps: int, repeats: int) -> dict[str, list[float]]:
    """steps/s of ``repeats`` timed loops of ``steps`` steps per env (reset when an episode ends,
    the reset time included). The repeats are interleaved across the envs so that a change of
    machine load during the run affects all of them alike (the ratios are what matter)."""
    timed = {
        name: _Timed(env_id, action, min(steps, 2000)) for name, (env_id, action) in envs.items()
    }
    for r in range(repeats):
        for t in timed.values():
            t.env.reset(seed=r)
            t.rates.append(t.loop(steps))
    for t in timed.values():
        t.env.close()
    return {name: t.rates for name, t in timed.items()}


def kernel_steps_per_second(
    steps: int, repeats: int, gamma: float = 0.5, defaults: dict | None = None
) -> tuple[list[float], int]:
    """steps/s of :func:`run_episode` on maneuver T with the default law (whole episodes);
    ``defaults``: the version's settings (None: v1, ``V0_ENV_SETTINGS``: v0)."""
    from flexbase_env.env import FlexBaseEnv
    from flexbase_env.params import N_DIAG
    from flexbase_env.simulator import run_episode

    env = FlexBaseEnv(defaults=defaults)
    env.reset(seed=0)
    prm, n = env.prm, env.n_steps
    x0 = np.concatenate([env.model.reference_configuration, np.zeros(5)])
    hard = float(np.deg2rad(env.config.hard_speed_limit_deg_s))
    tol = env.config.sigma_min_tol
    hist = np.zeros((n, N_DIAG))
    k, st = run_episode(prm, x0.copy(), n, gamma, hard, tol, hist)  # warm-up
    episodes = max(1, steps // n)
    rates = []
    for _ in range(repeats):
        done = 0
        t0 = time.perf_counter()
        for _ in range(episodes):
            k, st = run_episode(prm, x0.copy(), n, gamma, hard, tol, hist)
            done += k
        rates.append(done / (time.perf_counter() - t0))
    return rates, n


STUDY_CODE = r"""
import sys, time
t0 = time.perf_counter()
try:
    from flexbase.evaluate.study import run_study
except ImportError as exc:
    print("IMPORT-ERROR", exc)
    sys.exit(3)
t1 = time.perf_counter()
res = run_study(out_dir=None, jobs=None)
t2 = time.perf_counter()
try:
    n = len(res)
except TypeError:
    n = -1
print(f"RESULT import_s={t1 - t0:.3f} run_s={t2 - t1:.3f} rows={n}")
"""


def study_wall_time(timeout: float = 600.0) -> str:
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(
            [sys.executable, "-c", STUDY_CODE],
            capture_output=True,
            text=True,
            timeout=timeout,
            cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
        )
    except subprocess.TimeoutExpired:
        return f"study: timed out after {timeout:.0f} s"
    wall = time.perf_counter() - t0
    if proc.returncode == 3:
        return "study: not available (" + proc.stdout.strip().removeprefix("IMPORT-ERROR ") + ")"
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
        return f"study: failed (exit {proc.returncode}): {' | '.join(tail)}"
    line = next((ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT")), "RESULT ?")
    return (
        f"study: {wall:.2f} s wall in a fresh interpreter (start-up, imports and numba cache "
        f"included; {line.removeprefix('RESULT ').strip()})"
    )


def fmt(rates: list[float]) -> str:
    return f"best {max(rates):10.0f}  median {statistics.median(rates):10.0f}"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=10000, help="env steps per timed repeat")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-study", action="store_true", help="skip the fixed-weight study")
    args = ap.parse_args(argv)

    import gymnasium as gym

    import flexbase_env  # noqa: F401  (registers FlexBase-v0, -v1)

    print(
        f"python {platform.python_version()}, numpy {np.__version__}, gymnasium {gym.__version__}, "
        f"flexbase_env {flexbase_env.__version__}; {platform.machine()}, "
        f"{os.cpu_count()} CPUs visible"
    )
    print(
        f"env steps/s through gymnasium.make (default args, fixed action, resets counted), "
        f"{args.repeats} x {args.steps} steps:"
    )
    envs = {
        "FlexBase-v1": ("FlexBase-v1", [0.5]),
        "FlexBase-v0": ("FlexBase-v0", [0.5]),
        "Pendulum-v1": ("Pendulum-v1", [0.0]),
    }
    mj = None
    try:
        import mujoco as mj

        envs["Reacher-v5"] = ("Reacher-v5", [0.0, 0.0])
    except ImportError:
        pass
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # gymnasium: "v0 is out of date"
        res = env_steps_per_second(envs, args.steps, args.repeats)
    for version in ("FlexBase-v1", "FlexBase-v0"):
        print(f"  {version + ' (γ=0.5)':<22} {fmt(res[version])}")
    print(f"  {'Pendulum-v1':<22} {fmt(res['Pendulum-v1'])}")
    if mj is not None:
        print(f"  {'Reacher-v5':<22} {fmt(res['Reacher-v5'])}  (mujoco {mj.__version__})")
    else:
        print("  Reacher-v5             not available (mujoco not importable)")
    for version in ("FlexBase-v1", "FlexBase-v0"):
        fb = res[version]
        for other in ("Reacher-v5", "Pendulum-v1"):
            if other in res:
                o = res[other]
                print(
                    f"ratio {version}/{other.split('-')[0]}: best {max(fb) / max(o):.2f}, "
                    f"median {statistics.median(fb) / statistics.median(o):.2f}"
                )

    from flexbase_env.config import V0_ENV_SETTINGS

    for version, defaults in (("v1", None), ("v0", V0_ENV_SETTINGS)):
        rates, n = kernel_steps_per_second(max(args.steps, 20000), args.repeats, defaults=defaults)
        print(
            f"raw kernel simulator.run_episode, {version} settings (maneuver T, rw_de/W1, γ=0.5, "
            f"{n}-step episodes): {fmt(rates)} steps/s"
        )
    if args.no_study:
        print("study: skipped (--no-study)")
    else:
        print(study_wall_time(), flush=True)


if __name__ == "__main__":
    main()
