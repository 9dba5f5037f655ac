"""Benchmark of the batched FlexBase vector env. A script that prints numbers::

    python benchmarks/bench_vector.py [--env FlexBase-v0|FlexBase-v1] [--sizes 1 16 256 1024 4096]
        [--repeats 3] [--no-ppo]

In one run, interleaved so that the machine's load affects all alike:

1. steps/s (env steps, i.e. num_envs × vector steps, per second; fixed action, autoresets
   counted) of the native batched env ``gymnasium.make_vec("FlexBase-v0", num_envs=N,
   vectorization_mode="vector_entry_point")`` (serial kernel, and ``parallel=True``: numba
   threads), of Gymnasium's native ``CartPole-v1`` vector env at the same N, and of the single
   ``FlexBase-v0`` through ``gymnasium.make``; best and median over the repeats;
2. where the time of one batched step goes: the compiled kernel alone
   (:func:`flexbase_env.batch_kernel.advance_soa`) against the whole ``step``;
3. SB3 PPO training fps (``model.learn``, rollout + update, default hyper-parameters but
   ``n_steps`` = 2048 / N) on :class:`flexbase_env.sb3.FlexBaseSB3VecEnv` and on
   ``DummyVecEnv`` / ``SubprocVecEnv`` of single envs, N = 16 and 64.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np
from bench_env import _Timed


def _vector_rate(envs, action, steps: int, min_s: float = 0.0) -> float:
    """env steps/s of ``steps`` vector steps, continued until ``min_s`` seconds have passed."""
    t0 = time.perf_counter()
    done = 0
    while done < steps or time.perf_counter() - t0 < min_s:
        envs.step(action)
        done += 1
    return done * envs.num_envs / (time.perf_counter() - t0)


def step_rates(env_id: str, sizes, repeats: int, env_steps: int, min_s: float) -> dict:
    """steps/s per (name, N); every case is warmed up, then timed ``repeats`` times (vector
    envs: at least 5 steps and ``min_s`` seconds; the single env: ``env_steps`` steps)."""
    import gymnasium as gym

    import flexbase_env  # noqa: F401

    single = _Timed(env_id, [0.5], 2000)  # the single env, as bench_env.py times it
    cases = {}
    for n in sizes:
        fb = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
        fbp = gym.make_vec(
            env_id, num_envs=n, vectorization_mode="vector_entry_point", parallel=True
        )
        cp = gym.make_vec("CartPole-v1", num_envs=n, vectorization_mode="vector_entry_point")
        for name, e, act in (
            ("flexbase", fb, np.full((n, 1), 0.5, np.float32)),
            ("flexbase_parallel", fbp, np.full((n, 1), 0.5, np.float32)),
            ("cartpole", cp, np.ones(n, np.int64)),
        ):
            e.reset(seed=0)
            _vector_rate(e, act, 5)  # compilation, baseline runs
            cases[(name, n)] = e, act
    rates: dict = {key: [] for key in cases}
    rates[("single", 1)] = []
    for _ in range(repeats):
        rates[("single", 1)].append(single.loop(env_steps))
        for key, (e, act) in cases.items():
            rates[key].append(_vector_rate(e, act, 5, min_s))
    return rates, cases


def kernel_share(envs, steps: int) -> tuple[float, float]:
    """(µs per env-step in the compiled kernel, µs per env-step of the whole ``step``)."""
    v = envs.unwrapped
    n = v.num_envs
    act = np.full((n, 1), 0.5, np.float32)
    g = np.full(n, 0.5)
    active = np.ones(n, bool)
    t0 = time.perf_counter()
    for _ in range(steps):
        v._kernel(
            v._P,
            v._X,
            v._D,
            v._k,
            g,
            v._hard,
            v._tol,
            v._ef_ref,
            v._obs,
            active,
            v._status,
        )
        np.minimum(v._k, v._n_steps - 1, out=v._k)  # stay inside the episode
    kern = (time.perf_counter() - t0) / (steps * n) * 1e6
    v.reset(seed=0)
    t0 = time.perf_counter()
    for _ in range(steps):
        envs.step(act)
    whole = (time.perf_counter() - t0) / (steps * n) * 1e6
    return kern, whole


def ppo_fps(env_id: str, n: int, kind: str, timesteps: int) -> float:
    import functools

    import gymnasium as gym
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    import flexbase_env  # noqa: F401
    from flexbase_env import V0_ENV_SETTINGS
    from flexbase_env.sb3 import FlexBaseSB3VecEnv

    if kind == "adapter":
        venv = FlexBaseSB3VecEnv(n, **(dict(V0_ENV_SETTINGS) if env_id == "FlexBase-v0" else {}))
    else:
        fns = [functools.partial(gym.make, env_id) for _ in range(n)]
        venv = DummyVecEnv(fns) if kind == "dummy" else SubprocVecEnv(fns, start_method="fork")
    model = PPO(
        "MlpPolicy", venv, n_steps=max(1, 2048 // n), batch_size=64, seed=0, device="cpu", verbose=0
    )
    model.learn(2048)  # warm-up: one rollout and update
    t0 = time.perf_counter()
    start = model.num_timesteps
    model.learn(timesteps, reset_num_timesteps=False)
    fps = (model.num_timesteps - start) / (time.perf_counter() - t0)
    venv.close()
    return fps


def fmt(r: list[float]) -> str:
    return f"{max(r):>12,.0f} {statistics.median(r):>12,.0f}"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="FlexBase-v0", choices=["FlexBase-v0", "FlexBase-v1"])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1, 16, 256, 1024, 4096])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument(
        "--env-steps", type=int, default=20_000, help="steps per timed repeat of the single env"
    )
    ap.add_argument(
        "--min-seconds", type=float, default=0.5, help="each timed repeat runs at least this long"
    )
    ap.add_argument("--no-ppo", action="store_true")
    ap.add_argument("--ppo-timesteps", type=int, default=8192)
    args = ap.parse_args(argv)

    import gymnasium as gym
    import numba

    print(
        f"python {platform.python_version()}, numpy {np.__version__}, numba {numba.__version__}, "
        f"gymnasium {gym.__version__}; {platform.machine()}, {os.cpu_count()} CPUs visible, "
        f"numba threads {numba.get_num_threads()}; load average {os.getloadavg()[0]:.2f}"
    )
    rates, cases = step_rates(args.env, args.sizes, args.repeats, args.env_steps, args.min_seconds)
    single = rates[("single", 1)]
    print(
        f"\nsteps/s (best, median of {args.repeats}); single {args.env} via gymnasium.make: "
        f"{fmt(single)}",
        flush=True,
    )
    print(
        f"{'N':>5} | {'FlexBase vector':>25} | {'FlexBase vector parallel':>25} | "
        f"{'CartPole vector':>25} | {'x single':>8} | {'/ CartPole':>10}"
    )
    for n in args.sizes:
        fb, fbp, cp = (
            rates[("flexbase", n)],
            rates[("flexbase_parallel", n)],
            rates[("cartpole", n)],
        )
        best = max(max(fb), max(fbp))
        print(
            f"{n:>5} | {fmt(fb)} | {fmt(fbp)} | {fmt(cp)} | {best / max(single):>8.2f} | "
            f"{best / max(cp):>10.3f}"
        )
    n_k = 256 if 256 in args.sizes else args.sizes[-1]
    kern, whole = kernel_share(cases[("flexbase", n_k)][0], max(20, 5 * args.env_steps // n_k))
    print(
        f"\nN = {n_k}: {whole:.2f} µs per env-step in step(), of which {kern:.2f} µs in the "
        f"compiled kernel advance_soa ({100 * kern / whole:.0f} %)"
    )
    if args.no_ppo:
        print("\nPPO: skipped (--no-ppo)")
        return
    print(
        f"\nSB3 PPO training fps (learn({args.ppo_timesteps}) after a 2048-step warm-up, "
        "n_steps = 2048 / N, batch 64, 10 epochs):"
    )
    for n in (16, 64):
        line = []
        for kind in ("adapter", "dummy", "subproc"):
            line.append(f"{kind} {ppo_fps(args.env, n, kind, args.ppo_timesteps):>8,.0f}")
        print(f"  N = {n:>3}: " + "   ".join(line), flush=True)


if __name__ == "__main__":
    main()
