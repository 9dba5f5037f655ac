"""How much arithmetic one FlexBase env step is, and what rate the machine allows. A script that
prints numbers::

    python benchmarks/op_count.py [--steps 20] [--n 256]

1. **Operations per env step, counted.** The scalar kernel's env step
   (:func:`flexbase_env.simulator.advance`, the operations the batch kernel performs per env,
   bit for bit) runs as plain Python (``NUMBA_DISABLE_JIT=1``, in a subprocess) on numbers that
   count every floating-point operation applied to them: additions and subtractions,
   multiplications, divisions, square roots, comparisons (selects in the vectorised kernel) and
   the rest (floor, abs, negation, finiteness tests). Averaged over ``--steps`` steps of the T
   maneuver (γ = 0.5, RW-DE, W1) from the middle of the episode, for the v0 and the v1 settings.
2. **The machine's vector arithmetic rate,** measured: a compiled loop of independent
   multiply-add chains (no FMA contraction, as the kernels: ``fastmath=False``) vectorised
   across an array like the batch kernel's loops, in floating-point operations per second on
   one core; as numba compiles it (LLVM picks 4 doubles per vector here) and, in a subprocess,
   with LLVM forced to 8 doubles per vector (AVX-512; a process-wide LLVM option, which the
   package does not set).
3. **What that implies:** the batch kernel's measured rate (one core, N envs, v0) in operations
   per second, and the rate Gymnasium's CartPole-v1 native vector env reaches at the same N
   (measured here), converted into the operations per second FlexBase would need to match it.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

CATEGORIES = ("add", "mul", "div", "sqrt", "cmp", "other")


def _in_subprocess(*args: str, **env: str):
    """This script with ``args`` in a fresh interpreter; its last output line as JSON."""
    out = subprocess.run(
        [sys.executable, __file__, *args],
        env=dict(os.environ, **env),
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


class _Counted:
    """A float that counts the operations applied to it (module-level tally)."""

    __slots__ = ("v",)
    tally = dict.fromkeys(CATEGORIES, 0)

    def __init__(self, v):
        self.v = float(v.v if isinstance(v, _Counted) else v)

    @staticmethod
    def _val(o):
        return o.v if isinstance(o, _Counted) else o

    def _op(self, kind, value):
        _Counted.tally[kind] += 1
        return _Counted(value)

    def __add__(self, o):
        return self._op("add", self.v + self._val(o))

    def __radd__(self, o):
        return self._op("add", self._val(o) + self.v)

    def __sub__(self, o):
        return self._op("add", self.v - self._val(o))

    def __rsub__(self, o):
        return self._op("add", self._val(o) - self.v)

    def __mul__(self, o):
        return self._op("mul", self.v * self._val(o))

    def __rmul__(self, o):
        return self._op("mul", self._val(o) * self.v)

    def __truediv__(self, o):
        o = self._val(o)
        return self._op("div", self.v / o if o != 0 else np.copysign(np.inf, self.v) * np.sign(o))

    def __rtruediv__(self, o):
        return self._op("div", self._val(o) / self.v if self.v != 0 else np.inf)

    def __pow__(self, p):
        if p == 2:
            return self._op("mul", self.v * self.v)
        return self._op("other", self.v**p)

    def __neg__(self):
        return self._op("other", -self.v)

    def __abs__(self):
        return self._op("other", abs(self.v))

    def _cmp(self, r):
        _Counted.tally["cmp"] += 1
        return r

    def __lt__(self, o):
        return self._cmp(self.v < self._val(o))

    def __le__(self, o):
        return self._cmp(self.v <= self._val(o))

    def __gt__(self, o):
        return self._cmp(self.v > self._val(o))

    def __ge__(self, o):
        return self._cmp(self.v >= self._val(o))

    def __eq__(self, o):
        return self._cmp(self.v == self._val(o))

    def __ne__(self, o):
        return self._cmp(self.v != self._val(o))

    __hash__ = None

    def __float__(self):
        return self.v

    def __int__(self):
        return int(self.v)

    def __index__(self):
        return int(self.v)

    def __bool__(self):
        return self.v != 0.0


class _CountingNumpy:
    """The ``np`` of the kernel modules during the count: float arrays hold counted numbers,
    the element functions count themselves; everything else is numpy's."""

    def __getattr__(self, name):
        return getattr(np, name)

    @staticmethod
    def _array(shape, dtype, fill):
        if dtype is not None and np.dtype(dtype).kind != "f":
            return np.full(shape, fill, dtype)
        a = np.empty(shape, object)
        for idx in np.ndindex(a.shape):
            a[idx] = _Counted(fill)
        return a

    def empty(self, shape, dtype=None):
        return self._array(shape, dtype, 0.0)

    def zeros(self, shape, dtype=None):
        return self._array(shape, dtype, 0.0)

    def ones(self, shape, dtype=None):
        return self._array(shape, dtype, 1.0)

    def eye(self, n, dtype=None):
        a = self._array((n, n), dtype, 0.0)
        for i in range(n):
            a[i, i] = _Counted(1.0)
        return a

    @staticmethod
    def _unary(kind, f, x):
        if isinstance(x, _Counted):
            _Counted.tally[kind] += 1
            return _Counted(f(x.v))
        return f(x)

    def sqrt(self, x):
        return self._unary("sqrt", np.sqrt, x)

    def floor(self, x):
        return self._unary("other", np.floor, x)

    def abs(self, x):
        return self._unary("other", np.abs, x)

    def isfinite(self, x):
        if isinstance(x, _Counted):
            _Counted.tally["other"] += 1
            return bool(np.isfinite(x.v))
        return np.isfinite(x)


def _count_main(steps: int) -> dict:
    import flexbase_env
    from flexbase_env import dynamics, kinematics, laws, simulator, trig
    from flexbase_env.env import FlexBaseEnv

    assert os.environ.get("NUMBA_DISABLE_JIT") == "1"
    shim = _CountingNumpy()
    result = {}
    for version in ("FlexBase-v0", "FlexBase-v1"):
        kw = flexbase_env.V0_ENV_SETTINGS if version == "FlexBase-v0" else {}
        env = FlexBaseEnv(maneuver="T", **kw)
        env.reset(seed=0)
        for _ in range(env.n_steps // 2):  # to the middle of the maneuver, uncounted
            env.step(np.array([0.5]))

        def obj(a):
            out = np.empty(a.shape, object)
            for idx in np.ndindex(a.shape):
                out[idx] = _Counted(a[idx])
            return out

        prm, x, diag = obj(env.prm), obj(env._x), obj(env._diag)
        x_prev, diag_prev = obj(env._x_prev), obj(env._diag_prev)
        obs = obj(env._obs.astype(np.float64))
        mods = (simulator, dynamics, kinematics, laws, trig)
        saved = [m.np for m in mods]
        for m in mods:
            m.np = shim
        _Counted.tally = dict.fromkeys(CATEGORIES, 0)
        try:
            k = env._k
            for _ in range(steps):
                st = simulator.advance(
                    prm, x, x_prev, diag, diag_prev, k, 0.5, env._hard_limit,
                    env.config.sigma_min_tol, env._ef_ref, obs,
                )  # fmt: skip
                assert st == simulator.OK, st
                k += 1
        finally:
            for m, s in zip(mods, saved, strict=True):
                m.np = s
        result[version] = {c: v / steps for c, v in _Counted.tally.items()}
    return result


_CHAINS, _DEPTH = 16, 16


def _peak_kernel():
    """A compiled loop over an array whose body is straight-line code like the batch kernel's:
    :data:`_CHAINS` independent multiply-add chains of :data:`_DEPTH` steps per element (enough
    independent work to fill the FP pipelines), so LLVM vectorises it across the elements."""
    from numba import njit

    lines = ["def chains(x, y):", "    for i in range(x.shape[0]):", "        v = x[i]"]
    lines += [f"        a{j} = v + {j}.0" for j in range(_CHAINS)]
    for _ in range(_DEPTH):
        lines += [f"        a{j} = a{j} * 0.999 + 0.001" for j in range(_CHAINS)]
    lines.append("        y[i] = " + " + ".join(f"a{j}" for j in range(_CHAINS)))
    ns: dict = {}
    exec("\n".join(lines), ns)  # noqa: S102 (generated from the constants above)
    return njit(cache=False, fastmath=False)(ns["chains"])


def vector_peak(n: int = 1024, reps: int = 2000) -> float:
    """Measured FP operations/s of one core on vectorised multiply-add chains (no FMA)."""
    chains = _peak_kernel()
    x = np.random.default_rng(0).random(n)
    y = np.empty(n)
    chains(x, y)
    best = np.inf
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(reps):
            chains(x, y)
        best = min(best, time.perf_counter() - t0)
    ops = n * (_CHAINS + 2 * _CHAINS * _DEPTH + _CHAINS - 1) * reps
    return ops / best


def kernel_rate(n: int, seconds: float = 2.0) -> float:
    """env steps/s of the batch kernel alone (serial, one thread), v0 defaults, N envs."""
    import gymnasium as gym

    import flexbase_env  # noqa: F401

    v = gym.make_vec("FlexBase-v0", num_envs=n, vectorization_mode="vector_entry_point").unwrapped
    v.reset(seed=0)
    g = np.full(n, 0.5)
    act = np.ones(n, bool)
    k0 = np.full(n, 100, np.int64)
    best = 0.0
    for _ in range(3):
        X, D = v._X.copy(), v._D.copy()
        t0 = time.perf_counter()
        done = 0
        while time.perf_counter() - t0 < seconds / 3:
            k = k0.copy()
            v._kernel(v._P, X, D, k, g, v._hard, v._tol, v._ef_ref, v._obs, act, v._status)
            done += 1
        best = max(best, done * n / (time.perf_counter() - t0))
    return best


def cartpole_rate(n: int, seconds: float = 2.0) -> float:
    import gymnasium as gym

    cp = gym.make_vec("CartPole-v1", num_envs=n, vectorization_mode="vector_entry_point")
    cp.reset(seed=0)
    a = np.ones(n, np.int64)
    best = 0.0
    for _ in range(3):
        t0 = time.perf_counter()
        done = 0
        while time.perf_counter() - t0 < seconds / 3:
            cp.step(a)
            done += 1
        best = max(best, done * n / (time.perf_counter() - t0))
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20, help="env steps counted per version")
    ap.add_argument("--n", type=int, default=256, help="batch size of the rates")
    ap.add_argument("--count-only", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--wide-peak-only", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.count_only:
        print(json.dumps(_count_main(args.steps)))
        return
    if args.wide_peak_only:  # LLVM forced to 8 doubles per vector (AVX-512), this process only
        import llvmlite.binding as llvm

        llvm.set_option("", "-force-vector-width=8")
        print(json.dumps(vector_peak()))
        return
    counts = _in_subprocess("--count-only", "--steps", str(args.steps), NUMBA_DISABLE_JIT="1")
    print(f"floating-point operations per env step (T, γ = 0.5, mean of {args.steps} steps):")
    print("| version | " + " | ".join(CATEGORIES) + " | all |")
    print("|---|" + "---:|" * (len(CATEGORIES) + 1))
    for version, c in counts.items():
        cells = " | ".join(f"{c[k]:,.0f}" for k in CATEGORIES)
        print(f"| {version} | {cells} | {sum(c.values()):,.0f} |")
    ops = sum(counts["FlexBase-v0"].values())
    peak = vector_peak()
    wide = _in_subprocess("--wide-peak-only")
    kern = kernel_rate(args.n)
    cp = cartpole_rate(args.n)
    print(
        f"\nmeasured vector peak, one core (mul + add chains, no FMA): {peak / 1e9:.1f} GFLOP/s "
        f"as compiled (4 doubles per vector); {wide / 1e9:.1f} GFLOP/s with LLVM forced to 8 "
        f"doubles per vector (AVX-512)"
    )
    print(
        f"batch kernel, v0, N = {args.n}, one core: {kern:,.0f} env steps/s = "
        f"{kern * ops / 1e9:.1f} G op/s ({kern * ops / peak:.0%} of the measured peak)"
    )
    print(
        f"CartPole-v1 native vector env, N = {args.n}: {cp:,.0f} steps/s; at {ops:,.0f} ops per "
        f"step FlexBase-v0 would need {cp * ops / 1e9:.1f} G op/s = "
        f"{cp * ops / peak:.1f} cores at the measured peak, {cp * ops / wide:.1f} at the "
        f"AVX-512 peak (machine: {os.cpu_count()} cores)"
    )


if __name__ == "__main__":
    main()
