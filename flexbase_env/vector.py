"""``FlexBase-v1`` as a native batched Gymnasium vector env: one state array for N envs, one
compiled kernel call per step.

    envs = gymnasium.make_vec("FlexBase-v1", num_envs=256, vectorization_mode="vector_entry_point",
                              law=["rw_de", "gpm"] * 128, maneuver="random")

The physics is the single env's, bit for bit: the structure-of-arrays kernel
:func:`flexbase_env.batch_kernel.advance_soa` performs the operations of
:func:`flexbase_env.simulator.advance` (the function :meth:`FlexBaseEnv.step` calls) for all rows
at once, vectorised across envs, on a state held in structure-of-arrays form. Episode set-up
(maneuver, its random draw, the model, the parameter vector, the baseline normalisation) is done
by one :class:`FlexBaseEnv` per row, whose reset is copied into the batch, so resets are the
single env's too. Episode ends, rewards and the ``info`` arrays come from one more compiled call
(:func:`flexbase_env.batch_task.step_outputs`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import observation as O
from .batch_kernel import N_X, advance_soa, advance_soa_parallel, soa_column
from .batch_task import (
    INFO_KEYS,
    SCALAR_KEYS,
    VEC3_KEYS,
    VEC5_KEYS,
    step_inputs,
    step_outputs,
)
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
        # one structure-of-arrays state for all envs (blocked layout of batch_kernel.to_soa);
        # the sub-envs reset into their own buffers, copied in by _reset_env, and write their
        # observation straight into their row of the batch's
        self._X = np.zeros(n * N_X)
        self._D = np.zeros(n * N_DIAG)
        self._P = np.zeros(n * N_PARAMS)
        self._obs = np.zeros((n, O.OBS_DIM), np.float32)
        for i, env in enumerate(self.envs):
            env._bind_observation(self._obs[i])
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
        self._k = np.zeros(n, np.int64)
        self._n_steps = np.zeros(n, np.int64)
        self._ef_ref = np.ones(n)
        self._ef_base = np.zeros((n, 1))  # baseline E_f(t) rows for baseline_subtract envs
        self._status = np.zeros(n, np.int64)
        self._done = np.zeros(n, bool)  # ended at the last step (NextStep: reset at this one)
        self._started = False
        self._all = np.ones(n, bool)
        self._no_reason = np.full(n, STATUS_NAMES[0], dtype=object)
        self._mask_keys = ["_" + key for key in INFO_KEYS]

        self.single_action_space = self.envs[0].action_space
        self.action_space = batch_space(self.single_action_space, n)
        self.single_observation_space = self.envs[0].observation_space
        self.observation_space = batch_space(self.single_observation_space, n)

    # ------------------------------------------------------------------ helpers
    def _reset_env(self, i: int, seed: int | None, options: dict | None, infos: dict) -> None:
        env = self.envs[i]
        _obs, info = env.reset(seed=seed, options=options)
        soa_column(self._P, self.num_envs, i)[:] = env.prm
        soa_column(self._X, self.num_envs, i)[:] = env._x
        soa_column(self._D, self.num_envs, i)[:] = env._diag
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
        chosen = self._all if mask is None else np.asarray(mask, bool).reshape(n)
        if mode == AutoresetMode.DISABLED and (self._done & chosen).any():
            raise RuntimeError(
                "autoreset_mode='Disabled': reset the envs that ended (indices "
                f"{np.flatnonzero(self._done & chosen).tolist()}) with "
                "options['reset_mask']"
            )
        gamma = np.empty(n)
        active = np.empty(n, bool)
        resetting = np.empty(n, bool)
        bad = step_inputs(
            a.reshape(n),
            self._done,
            chosen,
            mode == AutoresetMode.NEXT_STEP,
            gamma,
            active,
            resetting,
        )
        if bad >= 0:
            raise ValueError(
                f"actions[{bad}]: γ must be a finite number in [0, 1], got {a.reshape(n)[bad]!r}"
            )
        st = self._status
        self._kernel(
            self._P,
            self._X,
            self._D,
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
            self._X,
            self._D,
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
        names = _NAMES[st] if st.any() else self._no_reason.copy()
        if not active.all():
            names[~active] = None
        step_info = dict(zip(INFO_KEYS, (*scalars, *vec3, *vec5, names), strict=True))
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
            infos = dict(step_info)
            masks = np.repeat(active[None, :], len(INFO_KEYS), axis=0)
            infos.update(zip(self._mask_keys, masks, strict=True))
            if resetting.any():
                for i in np.flatnonzero(resetting):
                    self._reset_env(int(i), None, None, infos)
        self._done = ended if mask is None else np.where(chosen, ended, self._done)
        if self.render_mode is not None and active[0]:
            env0 = self._sync_env0()
            env0._ee_trace.append(env0.model.ee_position_inertial(env0._x[:5]))
        return self._obs.copy(), rewards, terminated, truncated, infos

    def _sync_env0(self) -> FlexBaseEnv:
        """Env 0 with the batch's current state, step count and diagnostics (for render)."""
        env0 = self.envs[0]
        env0._k = int(self._k[0])
        env0._x[:] = soa_column(self._X, self.num_envs, 0)
        env0._diag[:] = soa_column(self._D, self.num_envs, 0)
        return env0

    def render(self):
        """The frame of env 0 (``render_mode="rgb_array"``), else None."""
        if self.render_mode != "rgb_array":
            return None
        return self._sync_env0().render()

    def close_extras(self, **kwargs: Any) -> None:
        for env in self.envs:
            env.close()
