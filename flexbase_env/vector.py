"""``FlexBase-v1`` as a native batched Gymnasium vector env: one state array for N envs, one
compiled kernel call per step.

    envs = gymnasium.make_vec("FlexBase-v1", num_envs=256, vectorization_mode="vector_entry_point",
                              law=["rw_de", "gpm"] * 128, maneuver="random")

The physics is the single env's, bit for bit: the structure-of-arrays kernel
:func:`flexbase_env.batch_kernel.advance_soa` performs the operations of
:func:`flexbase_env.simulator.advance` (the function :meth:`FlexBaseEnv.step` calls) for all rows
at once, vectorised across envs. Episode set-up (maneuver, its random draw, the model,
the parameter vector, the baseline normalisation) is done by one :class:`FlexBaseEnv` per row
whose state buffers are rows of the batch arrays, so resets are the single env's too. Rewards
and the ``info`` arrays are computed for the whole batch with numpy.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import observation as O
from .batch_kernel import advance_soa, advance_soa_parallel
from .batch_task import INFO_KEYS, SCALAR_KEYS, VEC3_KEYS, VEC5_KEYS, step_outputs
from .env import FlexBaseEnv
from .params import (
    N_DIAG,
    N_PARAMS,
)
from .simulator import STATUS_NAMES

_NAMES = np.array([STATUS_NAMES[i] for i in range(len(STATUS_NAMES))], dtype=object)
#: keyword arguments of FlexBaseEnv that may be given per env (as a list of num_envs values);
#: every EnvConfig key given as a keyword may be a list too
PER_ENV_ARGS = ("maneuver", "law", "weighting", "model", "config", "random_maneuver")


class FlexBaseVectorEnv(VectorEnv):
    """N ``FlexBase-v1`` envs stepped by one compiled call (see the module docstring).

    Arguments are those of :class:`~flexbase_env.env.FlexBaseEnv`; a *list* of ``num_envs``
    values gives one value per env (``maneuver``, ``law``, ``weighting``, ``model``, ``config``,
    ``random_maneuver`` and any ``EnvConfig`` keyword such as ``dt``). ``maneuver="random"`` is
    drawn per env from its own generator, seeded ``seed + i`` by ``reset(seed=seed)`` (as
    Gymnasium's ``SyncVectorEnv``). ``reset(options={"maneuver": [...]})`` switches maneuvers
    per env, ``options={"reset_mask": mask}`` resets only some envs.

    - ``autoreset_mode``: ``"NextStep"`` (default, Gymnasium 1.x), ``"SameStep"`` (the final
      observation and info in ``info["final_obs"]``, ``info["final_info"]``) or ``"Disabled"``.
    - ``info``: a dict of arrays with a boolean mask ``_key`` per key, as ``SyncVectorEnv``
      builds it from the single envs' infos.
    - ``render()``: the frame of env 0 (``render_mode="rgb_array"``).
    - ``parallel``: spread the blocks of 128 envs over numba's threads (``prange``); pays off
      from N > 128 on idle cores (see ``benchmarks/bench_vector.py``).
    """

    metadata = {
        "render_modes": ["rgb_array"],
        "render_fps": 25,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        maneuver: Any = "T",
        law: Any = None,
        weighting: Any = None,
        model: Any = None,
        config: Any = None,
        random_maneuver: Any = None,
        render_mode: str | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        parallel: bool = False,
        **overrides: Any,
    ) -> None:
        if (
            isinstance(num_envs, bool)
            or not isinstance(num_envs, (int, np.integer))
            or num_envs < 1
        ):
            raise ValueError(f"num_envs: must be an integer >= 1, got {num_envs!r}")
        n = self.num_envs = int(num_envs)
        try:
            self.autoreset_mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError(
                f"autoreset_mode: must be one of {[m.value for m in AutoresetMode]}, "
                f"got {autoreset_mode!r}"
            ) from None
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode}
        self.render_mode = render_mode
        self._kernel = advance_soa_parallel if parallel else advance_soa
        args = dict(
            maneuver=maneuver,
            law=law,
            weighting=weighting,
            model=model,
            config=config,
            random_maneuver=random_maneuver,
            **overrides,
        )
        per_env = {k: v for k, v in args.items() if isinstance(v, list)}
        for k, v in per_env.items():
            if len(v) != n:
                raise ValueError(
                    f"{k}: a list gives one value per env and needs num_envs = {n} "
                    f"entries, got {len(v)}"
                )
        shared = {k: v for k, v in args.items() if k not in per_env and v is not None}
        self.envs: list[FlexBaseEnv] = []
        models: dict = {}
        for i in range(n):
            kw = {**shared, **{k: v[i] for k, v in per_env.items()}}
            env = FlexBaseEnv(render_mode=render_mode if i == 0 else None, **kw)
            env._models = models.setdefault(env.model_config, {})  # share the model cache
            self.envs.append(env)
        # one state array for all envs; each sub-env's buffers are its rows
        self._x = np.zeros((n, 10))
        self._x_prev = np.zeros((n, 10))
        self._diag = np.zeros((n, N_DIAG))
        self._diag_prev = np.zeros((n, N_DIAG))
        self._obs = np.zeros((n, O.OBS_DIM), np.float32)
        for i, env in enumerate(self.envs):
            env._bind_state(
                self._x[i], self._x_prev[i], self._diag[i], self._diag_prev[i], self._obs[i]
            )
        cfgs = [env.config for env in self.envs]
        self._hard = np.array([env._hard_limit for env in self.envs])
        self._tol = np.array([c.sigma_min_tol for c in cfgs])
        self._dt = np.array([c.dt for c in cfgs])
        self._thd_limit = np.array([env._thd_limit for env in self.envs])
        self._w = np.array(
            [
                [c.reward.energy_weight, c.reward.speed_weight, c.reward.termination_weight]
                for c in cfgs
            ]
        ).T.copy()
        self._subtract = np.array([c.reward.baseline_subtract for c in cfgs])
        self._prm = np.zeros((n, N_PARAMS))
        self._k = np.zeros(n, np.int64)
        self._n_steps = np.zeros(n, np.int64)
        self._ef_ref = np.ones(n)
        self._ef_base = np.zeros((n, 1))  # baseline E_f(t) rows for baseline_subtract envs
        self._status = np.zeros(n, np.int64)
        self._done = np.zeros(n, bool)  # ended at the last step (NextStep: reset at this one)
        self._started = False

        self.single_action_space = self.envs[0].action_space
        self.action_space = batch_space(self.single_action_space, n)
        self.single_observation_space = self.envs[0].observation_space
        self.observation_space = batch_space(self.single_observation_space, n)

    # ------------------------------------------------------------------ helpers
    def _reset_env(self, i: int, seed: int | None, options: dict | None, infos: dict) -> None:
        env = self.envs[i]
        _obs, info = env.reset(seed=seed, options=options)
        self._prm[i] = env.prm
        self._k[i] = 0
        self._n_steps[i] = env.n_steps
        self._ef_ref[i] = env._ef_ref
        if self._subtract[i]:
            if env.n_steps > self._ef_base.shape[1]:
                grown = np.zeros((self.num_envs, env.n_steps))
                grown[:, : self._ef_base.shape[1]] = self._ef_base
                self._ef_base = grown
            self._ef_base[i, : env.n_steps] = env._ef_offset
        self._done[i] = False
        self._add_info(infos, info, i)

    @staticmethod
    def _with_masks(arrays: dict[str, np.ndarray], mask: np.ndarray) -> dict[str, np.ndarray]:
        """``arrays`` (already zero outside ``mask``) with their ``_key`` masks: rows of one
        fresh array, so that each key's mask is its own."""
        masks = np.repeat(mask[None, :], len(arrays), axis=0)
        out = {}
        for key, m in zip(arrays, masks, strict=True):
            out[key], out["_" + key] = arrays[key], m
        return out

    @staticmethod
    def _masked(arrays: dict[str, np.ndarray], mask: np.ndarray) -> dict[str, np.ndarray]:
        """The info arrays with entries outside ``mask`` zeroed (None for objects) and the
        ``_key`` masks, as ``VectorEnv._add_info`` builds them."""
        out = {}
        full = bool(mask.all())
        for key, a in arrays.items():
            if not full:
                a = a.copy()
                a[~mask] = None if a.dtype == object else 0
            out[key], out["_" + key] = a, mask.copy()
        return out

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | list | None = None, options: dict | None = None):
        n = self.num_envs
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed: a list needs num_envs = {n} entries, got {len(seeds)}")
        options = dict(options) if options else {}
        mask = options.pop("reset_mask", None)
        if mask is None:
            mask = np.ones(n, bool)
        else:
            mask = np.asarray(mask)
            if mask.shape != (n,) or mask.dtype != np.bool_ or not mask.any():
                raise ValueError(
                    f"options['reset_mask']: expected a bool array of shape ({n},) "
                    f"with at least one True, got {mask!r}"
                )
        per_env = {k: v for k, v in options.items() if isinstance(v, list)}
        for k, v in per_env.items():
            if len(v) != n:
                raise ValueError(
                    f"options[{k!r}]: a list needs num_envs = {n} entries, got {len(v)}"
                )
        infos: dict = {}
        for i in np.flatnonzero(mask):
            opt = {**options, **{k: v[i] for k, v in per_env.items()}} or None
            self._reset_env(int(i), seeds[i], opt, infos)
        self._started = True
        return self._obs.copy(), infos

    def step(self, actions):
        return self._step(actions, None)

    def _step(self, actions, mask: np.ndarray | None):
        """:meth:`step`; with ``mask`` only the envs where it is True advance (the others
        return reward 0, no episode end and masked-out infos), as
        :func:`flexbase_env.rollout.rollout_batch` uses it for episodes of different lengths."""
        if not self._started:
            raise RuntimeError("call reset() before step()")
        n = self.num_envs
        a = np.asarray(actions, dtype=np.float64)
        if a.size != n:
            raise ValueError(
                f"actions: expected shape ({n}, 1) (one weight γ per env), got {np.shape(actions)}"
            )
        mode = self.autoreset_mode
        chosen = np.ones(n, bool) if mask is None else np.asarray(mask, bool).reshape(n)
        if mode == AutoresetMode.DISABLED and (self._done & chosen).any():
            raise RuntimeError(
                "autoreset_mode='Disabled': reset the envs that ended (indices "
                f"{np.flatnonzero(self._done & chosen).tolist()}) with "
                "options['reset_mask']"
            )
        resetting = self._done & chosen & (mode == AutoresetMode.NEXT_STEP)
        # NextStep: the envs that ended last step reset, ignoring the action
        active = chosen & ~resetting
        gamma = a.reshape(n)
        bad = ~np.isfinite(gamma) & active
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(f"actions[{i}]: γ must be a finite number in [0, 1], got {gamma[i]!r}")
        gamma = np.where(active, np.minimum(np.maximum(gamma, 0.0), 1.0), 0.0)
        st = self._status
        self._kernel(
            self._prm,
            self._x,
            self._x_prev,
            self._diag,
            self._diag_prev,
            self._k,
            gamma,
            self._hard,
            self._tol,
            self._ef_ref,
            self._obs,
            active,
            st,
        )
        rewards = np.empty(n)
        terminated = np.empty(n, bool)
        truncated = np.empty(n, bool)
        scalars = np.empty((len(SCALAR_KEYS), n))
        vec3 = np.empty((len(VEC3_KEYS), n, 3))
        vec5 = np.empty((len(VEC5_KEYS), n, 5))
        step_outputs(
            self._x,
            self._diag,
            self._k,
            self._n_steps,
            st,
            active,
            gamma,
            self._dt,
            self._thd_limit,
            self._w,
            self._ef_ref,
            self._subtract,
            self._ef_base,
            rewards,
            terminated,
            truncated,
            scalars,
            vec3,
            vec5,
        )
        names = _NAMES[st]
        if not active.all():
            names[~active] = None
        parts = dict(zip(SCALAR_KEYS, scalars, strict=True))
        parts.update(zip(VEC3_KEYS, vec3, strict=True))
        parts.update(zip(VEC5_KEYS, vec5, strict=True))
        parts["termination_reason"] = names
        step_info = {key: parts[key] for key in INFO_KEYS}
        ended = terminated | truncated
        if mode == AutoresetMode.SAME_STEP and ended.any():
            final_obs = np.full(n, None, dtype=object)
            for i in np.flatnonzero(ended):
                final_obs[i] = self._obs[i].copy()
            infos = self._masked(step_info, active & ~ended)
            infos["final_obs"], infos["_final_obs"] = final_obs, ended.copy()
            infos["final_info"], infos["_final_info"] = self._masked(step_info, ended), ended.copy()
            for i in np.flatnonzero(ended):
                self._reset_env(int(i), None, None, infos)
            ended = np.zeros(n, bool)
        else:
            infos = self._with_masks(step_info, active)
            for i in np.flatnonzero(resetting):
                self._reset_env(int(i), None, None, infos)
        self._done = np.where(chosen, ended, self._done)
        if self.render_mode is not None and active[0]:
            env0 = self.envs[0]
            env0._k = int(self._k[0])
            env0._ee_trace.append(env0.model.ee_position_inertial(self._x[0, :5]))
        return self._obs.copy(), rewards, terminated, truncated, infos

    def render(self):
        """The frame of env 0 (``render_mode="rgb_array"``), else None."""
        if self.render_mode != "rgb_array":
            return None
        self.envs[0]._k = int(self._k[0])
        return self.envs[0].render()

    def close_extras(self, **kwargs: Any) -> None:
        for env in self.envs:
            env.close()
