"""``FlexBase-v1`` (and ``FlexBase-v0``): choose the composite weight γ of a redundancy law online."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import observation as O
from .config import (
    ConfigError,
    EnvConfig,
    ManeuverConfig,
    ModelConfig,
    RandomManeuverConfig,
    load_env_config,
    load_model_config,
)
from .maneuver import check_reach, load_random_config, resolve_maneuver
from .model import FlexBaseModel
from .params import (
    D_BNORM,
    D_EF,
    D_ERR,
    D_SIGMA,
    D_TAU,
    D_TAUSQ,
    D_THD_PEAK,
    D_THDD,
    D_U,
    N_DIAG,
    P_LAW,
)
from .simulator import (
    OK,
    STATUS_NAMES,
    advance,
    episode_params,
    fill_observation,
    reset_diagnostics,
    run_episode,
)
from .task import Reward

_BASELINE_CACHE: dict[bytes, tuple[float, np.ndarray]] = {}
_BASELINE_CACHE_MAX = 512
#: longest episode (steps): the baseline run at reset keeps a history of N_DIAG floats per step
#: (144 MB at this cap)
MAX_EPISODE_STEPS = 1_000_000
#: fewest sampling periods per maneuver: the command (eq. 126) is one sine period over T_m
MIN_MANEUVER_STEPS = 10


class FlexBaseEnv(gym.Env):
    """A 3-link redundant space robot on a flexible two-joint base (the SRMS), after the thesis'
    test model (§5). The end-effector follows a commanded point-to-point maneuver (eq. 126) in the
    robot-base frame {X0}; the robot's one degree of redundancy is resolved *inside* the env by a
    redundancy law of Table III that blends base-energy dissipation with robot-speed
    stabilisation through the weight γ. The agent chooses γ at every env step ``dt``; the law runs
    every ``control_dt`` (its sampling time Δt, eqs. 103, 111, 117; default ``dt``), dt = n·control_dt,
    γ held over the n control periods (like MuJoCo's frame_skip).

    ## Action Space

    | Num | Action                         | Min | Max |
    |-----|--------------------------------|-----|-----|
    | 0   | γ, weight of u_SRM in eq. (100) | 0   | 1   |

    ``Box(0, 1, (1,), float32)``. Values outside [0, 1] are clipped to it; a non-finite action
    raises ``ValueError``, a non-numeric one (a string, ``None``, a bool) ``TypeError``.
    γ = 1: every law reduces to the joint-speed-minimising u_SRM (eq. 104); γ → 0: pure
    base-vibration control (GPM → baseline, MM-family → feedback linearisation).

    ## Observation Space

    ``Box(-1e6, 1e6, (19,), float32)`` (γ_prev in [0, 1]): every entry is clipped to ±1e6 and a
    non-finite reading is reported as 0.

    | Num   | Observation                                           | Unit   |
    |-------|-------------------------------------------------------|--------|
    | 0-2   | robot joint speeds relative to the limit θ̇_i/θ̇_max     | –      |
    | 3-5   | robot joint speeds θ̇_i                                | rad/s  |
    | 6-7   | base deflection p = q_b − q_b,nominal                  | rad    |
    | 8-9   | base deflection rate ṗ                                 | rad/s  |
    | 10    | base energy E_f / mean E_f of the baseline run          | –      |
    | 11-12 | current commanded end-effector acceleration in {X0}     | m/s²   |
    | 13    | ‖B‖, control influence of the redundancy on the base    | kg·m² ¹ |
    | 14    | smallest singular value of J                            | m      |
    | 15-17 | robot joint angles θ_i                                  | rad    |
    | 18    | γ applied at the previous step (0 after reset)          | –      |

    The observation never contains the future of the maneuver (the operator assumption).
    ¹ ‖B‖ in the metric of B⁺ in use: ``wrench_metric: joint`` √(BᵀB) (kg·m²), ``modal``
    √(BᵀM⁻¹B) = ‖ΦᵀB‖ (kg^½·m), the control influence on the mass-normalised modes; the same
    value is ``info["B_norm"]``.

    ## Rewards

    r = −w_E E_f/Ē_f,base − w_θ Σ_i max(0, |θ̇_i|/θ̇_r − 1)² at every step (θ̇_r = θ̇_max unless
    ``reward.speed_margin`` puts it below the limit), where Ē_f,base is the
    time-mean base energy of the baseline law (u = 0) on the same maneuver (computed at reset,
    cached). On an instability termination −w_term·(remaining steps) is added, so that ending
    an episode early never pays. Defaults w_E = 1, w_θ = 10, w_term = 5 (``reward`` in the
    config). ``info`` carries every term (``reward_energy``, ``reward_speed``,
    ``reward_termination``), ``tau`` (of the last control period), ``tau_sq`` (mean τᵀτ over the
    control periods of the step) and ``thetad_peak`` (largest |θ̇_i| at their ends). With
    ``reward.baseline_subtract: true`` the energy term uses
    E_f(t) − E_f,base(t) (the baseline run at the same step) instead of E_f(t): the return
    changes by a per-maneuver constant, so the optimal policy is the same, but returns no longer
    vary with the maneuver's difficulty (lower-variance learning signal).

    ## Starting State

    Base at its nominal angles and at rest, robot at rest in its initial configuration
    (``robot_initial_deg`` of the model, or of the maneuver). The physics is deterministic;
    ``seed`` drives the random-maneuver generator only.

    ## Episode End

    - Termination (``info["termination_reason"]``): ``"joint_speed_limit"`` (a robot joint speed
      beyond ``hard_speed_limit_deg_s``, default 360 °/s), ``"singular_jacobian"`` (σ_min(J) below
      ``sigma_min_tol``), ``"non_finite"`` (the state is restored to the last finite one).
    - Stepping after the episode ended (or before the first reset) raises ``RuntimeError``:
      call ``reset()``.
    - Truncation: at the end of the settling period, t = ``duration_factor``·T_m (default 2·T_m,
      i.e. 600 steps for T, 700 for Y at Δt = 0.01 s). The episode length depends on the maneuver,
      so the limit is the env's own rather than a registry ``TimeLimit``.

    ## Arguments

    | Argument | Default | Meaning |
    |---|---|---|
    | ``maneuver`` | ``"T"`` | ``"T"``, ``"Y"``, ``"random"``, a mapping or ``ManeuverConfig`` |
    | ``law`` | ``"rw_de"`` | ``baseline``, ``gpm``, ``mm1``, ``rpa_de``, ``rw_de`` |
    | ``weighting`` | ``"W1"`` | ``W1`` = M_θθ(θ), ``W2`` = M_θθ(θ0), ``W3`` (eq. 121) |
    | ``model`` | Table II | ``ModelConfig``, YAML path or mapping |
    | ``config`` | ``EnvConfig()`` (listed in ``configs/env/default.yaml``) | ``EnvConfig``, YAML path or mapping |
    | ``random_maneuver`` | ``RandomManeuverConfig()`` (``configs/maneuvers/random.yaml``) | ranges of the generator |
    | ``render_mode`` | ``None`` | ``"rgb_array"`` |
    | ``defaults`` | ``None`` | ``EnvConfig`` values for keys not given otherwise (v0: ``V0_ENV_SETTINGS``) |
    | ``**overrides`` | | any ``EnvConfig`` key, e.g. ``dt=0.005``, ``joint_speed_limit_deg_s=90`` |

    ``reset(options={"maneuver": ...})`` switches the maneuver for that episode.

    A maneuver is checked at construction (given ones) and at every reset (all): its path must
    stay strictly inside the robot's reach (:func:`~flexbase_env.maneuver.check_reach`), the
    initial pose must not be singular (σ_min(J) > ``sigma_min_tol``), and the episode must span
    at least ``MIN_MANEUVER_STEPS`` samples of the maneuver and at most ``MAX_EPISODE_STEPS``.

    ## Version History

    - v0: initial release.
    - v0 (fidelity options, defaults unchanged and bit-identical): ``control_dt`` (law sampling
      time separate from the decision period), ``wrench_metric`` / ``modal_mass`` (B⁺ metric),
      maneuver ``payload_inertia``; ``info`` gains ``tau_sq`` and ``thetad_peak``; ‖B‖ in the
      observation is the one of the B⁺ metric in use.
    - v1: the defaults are the thesis reading (profile ``thesis``, docs/REPRODUCTION.md):
      ``wrench_metric: modal`` with ``modal_mass: structure`` (B⁺ posed in the mass-normalised
      modal coordinates of the base without the robot, eqs. 51, 82, 118–120, App. B),
      ``control_dt = 0.001`` (the law's sampling time Δt of eqs. 103, 111, 117; γ still chosen
      every ``dt = 0.01`` s, held over 10 control periods) and ``substeps = 1``. Why: it
      reproduces 12 of the 20 findings of §6–§8 against 7 for the v0 settings, and the stability
      finding of the fuzzy comparison (fixed γ 1e-5 unstable, 1e-2 and 5e-2 stable) holds at
      23 of 30 seeded poses against 0. Observation, action, reward and episode length are
      unchanged; ``dt`` must now be an integer multiple of ``control_dt`` (else a
      ``ConfigError``). ``FlexBase-v0`` stays registered with its settings
      (:data:`~flexbase_env.config.V0_ENV_SETTINGS`) and gives the same episodes as before.
    - v0 and v1 (batched kernel): sines and cosines from :func:`flexbase_env.trig.sincos` and the
      closed-form eigenvector in J⁺ change episodes at the rounding level only (joint angles
      within 5e-14 rad of the previous kernel over whole T and Y episodes).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}

    def __init__(
        self,
        maneuver: Any = "T",
        law: str | None = None,
        weighting: str | None = None,
        model: ModelConfig | str | Mapping | None = None,
        config: EnvConfig | str | Mapping | None = None,
        random_maneuver: RandomManeuverConfig | Mapping | None = None,
        render_mode: str | None = None,
        defaults: Mapping[str, Any] | None = None,
        **overrides: Any,
    ) -> None:
        if law is not None:
            overrides["law"] = law
        if weighting is not None:
            overrides["weighting"] = weighting
        self.config: EnvConfig = load_env_config(config, defaults, **overrides)
        self.model_config: ModelConfig = load_model_config(model)
        self.random_config = load_random_config(random_maneuver)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode: must be None or one of {self.metadata['render_modes']}, "
                f"got {render_mode!r}"
            )
        self.render_mode = render_mode
        self._maneuver_spec = maneuver
        self.reward_fn = Reward(self.config.reward)
        self.action_space = spaces.Box(0.0, 1.0, (1,), np.float32)
        self.observation_space = spaces.Box(*O.bounds(), (O.OBS_DIM,), np.float32)
        self._hard_limit = float(np.deg2rad(self.config.hard_speed_limit_deg_s))
        # the reward's speed threshold: the limit less the reward's margin
        self._thd_limit = float(
            np.deg2rad(self.config.joint_speed_limit_deg_s)
            * (1.0 - self.config.reward.speed_margin)
        )
        self._models: dict[tuple, FlexBaseModel] = {}
        #: named maneuver -> (maneuver, steps, model, kernel parameters): resets replay it
        self._named_episodes: dict[str, tuple] = {}
        if not (isinstance(maneuver, str) and maneuver == "random"):
            self._check_episode(resolve_maneuver(maneuver))  # validate eagerly
        self._obs = np.zeros(O.OBS_DIM, np.float32)
        self._diag = np.zeros(N_DIAG)
        self._x = np.zeros(10)
        self._x_prev = np.zeros(10)
        self._diag_prev = np.zeros(N_DIAG)
        self._ef_ref = 1.0
        self._ef_offset: np.ndarray | None = None
        self.maneuver: ManeuverConfig | None = None
        self.model: FlexBaseModel | None = None
        self.prm: np.ndarray | None = None
        self._k = 0
        self._n_steps = 0
        self._done = False
        self._ee_trace: list[np.ndarray] = []
        self._renderer = None

    # ------------------------------------------------------------------ helpers
    def _bind_observation(self, obs: np.ndarray) -> None:
        """Write the observation into ``obs`` (in place): :class:`~flexbase_env.vector.
        FlexBaseVectorEnv` passes a row of its batch array, so that ``reset`` fills it."""
        self._obs = obs

    def _model_for(self, m: ManeuverConfig) -> FlexBaseModel:
        key = (m.payload_mass, m.robot_initial_deg, m.payload_inertia)
        mdl = self._models.get(key)
        if mdl is None:
            if len(self._models) > 64:
                self._models.clear()
            mdl = FlexBaseModel(
                self.model_config, m.payload_mass, m.robot_initial_deg, m.payload_inertia
            )
            self._models[key] = mdl
        return mdl

    def _check_episode(self, m: ManeuverConfig) -> int:
        """Validate a maneuver against the model and the sampling (class docstring, Arguments);
        return the episode's number of steps."""
        cfg = self.config
        n_man = m.T_m / cfg.dt
        n_steps = int(round(cfg.duration_factor * n_man))
        if n_man < MIN_MANEUVER_STEPS:
            raise ConfigError(
                f"maneuver {m.name!r}: T_m = {m.T_m} s spans {n_man:.3g} sampling "
                f"periods of dt = {cfg.dt} s; at least {MIN_MANEUVER_STEPS} needed "
                f"(longer T_m or smaller dt)"
            )
        if n_steps > MAX_EPISODE_STEPS:
            raise ConfigError(
                f"maneuver {m.name!r}: duration_factor·T_m/dt = {cfg.duration_factor}"
                f"·{m.T_m}/{cfg.dt} = {n_steps} steps, more than MAX_EPISODE_STEPS ="
                f" {MAX_EPISODE_STEPS} (larger dt, shorter T_m or duration_factor)"
            )
        mdl = self._model_for(m)
        self._check_pose(mdl)
        check_reach(m, mdl.ee_position_relative(mdl.theta_initial), mdl.lengths[2:])
        return n_steps

    def _check_pose(self, mdl: FlexBaseModel) -> None:
        """Reject a singular initial robot pose, σ_min(J(θ0)) <= ``sigma_min_tol``."""
        theta0 = mdl.theta_initial
        smin = float(np.min(mdl.jacobian_singular_values(theta0)))
        if not smin > self.config.sigma_min_tol:
            raise ConfigError(
                f"robot_initial_deg: the initial pose {list(np.round(np.rad2deg(theta0), 6))} deg "
                f"is singular: σ_min(J) = {smin:.3g} m <= sigma_min_tol = "
                f"{self.config.sigma_min_tol} m"
            )

    def _baseline_run(self) -> tuple[float, np.ndarray]:
        """(time-mean E_f, E_f history) of the baseline law on the current maneuver, cached per
        parameter vector: one compiled fixed-γ episode (a few ms) per new maneuver."""
        prm = self.prm.copy()
        prm[P_LAW] = 0.0  # baseline
        key = prm.tobytes() + np.float64(self._n_steps).tobytes()
        hit = _BASELINE_CACHE.get(key)
        if hit is None:
            x = np.concatenate([self.model.reference_configuration, np.zeros(5)])
            hist = np.zeros((self._n_steps, N_DIAG))
            k, _st = run_episode(prm, x, self._n_steps, 0.0, np.inf, -1.0, hist)
            ef = hist[:k, D_EF]
            ef = np.where(np.isfinite(ef), ef, 0.0)  # a diverging baseline (unreachable maneuver)
            ef = np.concatenate([ef, np.full(self._n_steps - k, ef[-1] if k else 0.0)])
            ref = float(np.mean(ef)) if ef.size else 0.0
            if not np.isfinite(ref) or ref <= 1e-12:
                ref = 1e-12  # no motion (d_m = 0): avoid dividing by 0
            if len(_BASELINE_CACHE) >= _BASELINE_CACHE_MAX:
                _BASELINE_CACHE.clear()
            hit = _BASELINE_CACHE[key] = (ref, ef)
        return hit

    @property
    def time(self) -> float:
        """Simulated time of the current state (s)."""
        return self._k * self.config.dt

    @property
    def q(self) -> np.ndarray:
        return self._x[:5].copy()

    @property
    def qd(self) -> np.ndarray:
        return self._x[5:].copy()

    @property
    def n_steps(self) -> int:
        """Steps in the current episode (settling period included)."""
        return self._n_steps

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.prm = None  # a reset that fails on a bad maneuver leaves the env un-reset
        spec = self._maneuver_spec
        if options and "maneuver" in options:
            spec = options["maneuver"]
        x0_rel = None
        if isinstance(spec, str) and spec == "random":
            base = self._model_for(ManeuverConfig())
            self._check_pose(base)
            x0_rel = base.ee_position_relative(base.theta_initial)
        named = isinstance(spec, str) and spec != "random"
        episode = self._named_episodes.get(spec) if named else None
        if episode is None:  # resolve, check and set up (a named maneuver once per env)
            maneuver = resolve_maneuver(spec, self.np_random, x0_rel, self.random_config)
            n_steps = self._check_episode(maneuver)
            model = self._model_for(maneuver)
            episode = (maneuver, n_steps, model, episode_params(model, maneuver, self.config))
            if named:
                self._named_episodes[spec] = episode
        self.maneuver, self._n_steps, self.model, prm = episode
        self.prm = prm.copy()
        self._k = 0
        self._done = False
        self._x[:5] = self.model.reference_configuration
        self._x[5:] = 0.0
        self._ef_ref, ef_base = self._baseline_run()
        self._ef_offset = ef_base if self.config.reward.baseline_subtract else None
        reset_diagnostics(self.prm, self._x, self._diag)
        fill_observation(self.prm, self._x, self._diag, self._ef_ref, self._obs)
        self._ee_trace = [self.model.ee_position_inertial(self._x[:5])]
        info = {
            "t": 0.0,
            "maneuver": self.maneuver.name,
            "baseline_mean_energy": self._ef_ref,
            "base_energy": self._diag[D_EF],
            "q": self._x[:5].copy(),
            "qd": self._x[5:].copy(),
        }
        return self._obs.copy(), info

    def step(self, action):
        if self.prm is None:
            raise RuntimeError("call reset() before step()")
        if self._done:
            raise RuntimeError(
                "step() after the episode ended (terminated or truncated): call reset() first"
            )
        raw = None if action is None or isinstance(action, (str, bytes)) else np.asarray(action)
        if raw is None or raw.dtype.kind not in "iuf":
            raise TypeError(
                f"action: expected a number or a numeric array of shape (1,) (the "
                f"weight γ), got {type(action).__name__} {action!r}"
            )
        a = raw.astype(np.float64).reshape(-1)
        if a.shape != (1,):
            raise ValueError(f"action: expected shape (1,) (the weight γ), got {np.shape(action)}")
        gamma = a[0]
        if not np.isfinite(gamma):
            raise ValueError(f"action: γ must be a finite number in [0, 1], got {gamma!r}")
        gamma = min(max(float(gamma), 0.0), 1.0)
        status = advance(
            self.prm,
            self._x,
            self._x_prev,
            self._diag,
            self._diag_prev,
            self._k,
            gamma,
            self._hard_limit,
            self.config.sigma_min_tol,
            self._ef_ref,
            self._obs,
        )
        self._k += 1
        d = self._diag
        terminated = status != OK
        truncated = (not terminated) and self._k >= self._n_steps
        self._done = terminated or truncated
        ef = d[D_EF] if self._ef_offset is None else d[D_EF] - self._ef_offset[self._k - 1]
        r_e, r_s, r_t = self.reward_fn(
            ef / self._ef_ref,
            self._x[7:10],
            self._thd_limit,
            self._n_steps - self._k if terminated else 0,
        )
        info = {
            "t": self._k * self.config.dt,
            "gamma": gamma,
            "u": d[D_U],
            "theta_dd_cmd": d[D_THDD : D_THDD + 3].copy(),
            "q": self._x[:5].copy(),
            "qd": self._x[5:].copy(),
            "tau": d[D_TAU : D_TAU + 3].copy(),
            "tau_sq": d[D_TAUSQ],
            "thetad_peak": d[D_THD_PEAK],
            "base_energy": d[D_EF],
            "tracking_error": d[D_ERR],
            "B_norm": d[D_BNORM],
            "sigma_min_J": d[D_SIGMA],
            "reward_energy": r_e,
            "reward_speed": r_s,
            "reward_termination": r_t,
            "termination_reason": STATUS_NAMES[status],
        }
        if self.render_mode is not None:
            self._ee_trace.append(self.model.ee_position_inertial(self._x[:5]))
        return self._obs.copy(), r_e + r_s + r_t, terminated, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from .render import render_rgb

        return render_rgb(self)

    def close(self):
        self._renderer = None
