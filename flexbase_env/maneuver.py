"""Maneuvers: the thesis' trajectories T and Y (§6, App. F, eq. 126), maneuvers given as data,
and a seeded random-maneuver generator for training and generalisation tests."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from .config import ConfigError, ManeuverConfig, RandomManeuverConfig, from_dict, read_yaml

NAMED = ("T", "Y")
#: seed of the evaluation's ``random:N`` maneuvers. Training uses other seeds (its envs
#: ``seed + i``, i < n_envs, default seed 0; its validation set ``eval.seed``, default 1000).
EVALUATION_SEED = 2026
#: prefix of the names of ``random:N`` maneuvers (``random_01`` …)
RANDOM_PREFIX = "random_"
#: how many draws the random generator tries before giving up on the reachability check
_MAX_DRAWS = 1000
#: the straight path must stay inside this annulus of the robot's workspace (m), radius
#: measured from the robot base; the 3R robot reaches 0 … 2 m
REACH_BAND = (0.35, 1.85)


def named_maneuver(name: str) -> ManeuverConfig:
    """Trajectory ``"T"`` or ``"Y"`` from ``configs/maneuvers/<name>.yaml``."""
    if name not in NAMED:
        raise ConfigError(
            f"maneuver: must be one of {list(NAMED)}, 'random' or a mapping, got {name!r}"
        )
    return from_dict(
        ManeuverConfig, read_yaml(f"maneuvers/{name}.yaml", "maneuver"), f"maneuver {name}"
    )


def load_random_config(
    source: Mapping | RandomManeuverConfig | None = None,
) -> RandomManeuverConfig:
    """Ranges of the random generator (default: the :class:`RandomManeuverConfig` defaults, listed in
    ``configs/maneuvers/random.yaml``)."""
    if isinstance(source, RandomManeuverConfig):
        return source
    data = {} if source is None else source
    return from_dict(RandomManeuverConfig, data, "random_maneuver")


def path_radii(x0: np.ndarray, d_m: np.ndarray, n: int = 50) -> np.ndarray:
    """Distances from the robot base of n points along the straight relative path x0 → x0 + d_m
    (the path of eq. 126 is this segment, traversed monotonically)."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    return np.linalg.norm(
        np.asarray(x0, float)[None, :] + s * np.asarray(d_m, float)[None, :], axis=1
    )


def path_reachable(x0: np.ndarray, d_m: np.ndarray, band=REACH_BAND, n: int = 50) -> bool:
    """True if the straight relative path x0 → x0 + d_m stays inside the workspace band."""
    r = path_radii(x0, d_m, n)
    return bool(np.all((r >= band[0]) & (r <= band[1])))


def robot_reach(robot_lengths) -> tuple[float, float]:
    """Inner and outer radius of the planar 3R robot's workspace, max(0, 2 a_max − Σa) and Σa.
    Both circles are singular (J loses rank there), so a path must stay strictly between."""
    a = np.asarray(robot_lengths, float)
    return float(max(0.0, 2.0 * a.max() - a.sum())), float(a.sum())


def check_reach(m: ManeuverConfig, x0: np.ndarray, robot_lengths) -> None:
    """Raise :class:`ConfigError` if the maneuver's path from x0 leaves the robot's reach
    (:func:`robot_reach`), giving the distances; the same sampled path as the random
    generator's :func:`path_reachable`."""
    r_in, r_out = robot_reach(robot_lengths)
    r = path_radii(x0, m.d_m)
    if r.max() >= r_out or r.min() <= r_in:
        raise ConfigError(
            f"maneuver {m.name!r}: d_m = {list(m.d_m)} takes the end-effector out of reach: the "
            f"path from {r[0]:.2f} m to {r[-1]:.2f} m from the robot base spans "
            f"[{r.min():.2f}, {r.max():.2f}] m, the robot reaches only ({r_in:.2f}, {r_out:.2f}) m"
        )


def random_maneuver(
    rng: np.random.Generator,
    x0: np.ndarray,
    cfg: RandomManeuverConfig | None = None,
    name: str = "random",
) -> ManeuverConfig:
    """Draw payload, d_m (distance and direction in {X0}) and T_m uniformly in the configured
    ranges, rejecting paths from the initial end-effector position x0 that leave the workspace
    band :data:`REACH_BAND`."""
    cfg = load_random_config(cfg)
    for _ in range(_MAX_DRAWS):
        dist = rng.uniform(*cfg.distance)
        ang = np.deg2rad(rng.uniform(*cfg.direction_deg))
        d_m = dist * np.array([np.cos(ang), np.sin(ang)])
        payload = rng.uniform(*cfg.payload_mass)
        T_m = rng.uniform(*cfg.T_m)
        if path_reachable(np.asarray(x0, float), d_m):
            return ManeuverConfig(
                name=name,
                payload_mass=float(payload),
                d_m=(float(d_m[0]), float(d_m[1])),
                T_m=float(T_m),
            )
    raise ConfigError(
        "random_maneuver: no reachable maneuver found in the configured ranges "
        f"after {_MAX_DRAWS} draws (check distance and direction_deg)"
    )


def initial_ee_position(model_config=None) -> np.ndarray:
    """End-effector position in {X0} at the model's initial robot pose (where random maneuvers
    start); ``model_config`` as for :class:`~flexbase_env.model.FlexBaseModel`."""
    from .model import FlexBaseModel

    mdl = FlexBaseModel(model_config)
    return np.asarray(mdl.ee_position_relative(mdl.theta_initial), dtype=float)


def random_maneuvers(
    n: int,
    seed: int,
    cfg: RandomManeuverConfig | Mapping | None = None,
    model_config=None,
    progress=None,
) -> list[ManeuverConfig]:
    """The first ``n`` draws of :func:`random_maneuver` from ``numpy.random.default_rng(seed)``:
    the maneuvers an env made with ``maneuver="random"`` plays at its first ``n`` resets after
    ``reset(seed=seed)`` (Gymnasium seeds ``np_random`` the same way). All are named ``"random"``;
    callers rename them. ``progress(k)`` (optional) is called with the number drawn so far,
    every 100 draws and at the end."""
    rng = np.random.default_rng(seed)
    x0 = initial_ee_position(model_config)
    rcfg = load_random_config(cfg)
    out = []
    for i in range(n):
        out.append(random_maneuver(rng, x0, rcfg))
        if progress is not None and ((i + 1) % 100 == 0 or i + 1 == n):
            progress(i + 1)
    return out


def random_set(
    n: int,
    seed: int = EVALUATION_SEED,
    cfg: RandomManeuverConfig | Mapping | None = None,
    progress=None,
) -> list[ManeuverConfig]:
    """``random:N``: the ``n`` maneuvers of :func:`random_maneuvers` (stream
    ``default_rng(seed)``) named ``random_01`` … (the first k of ``random:N`` are those of
    ``random:k``)."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ConfigError(f"maneuvers: random:N needs an integer N >= 1, got {n!r}")
    width = max(2, len(str(n)))
    return [
        dataclasses.replace(m, name=f"{RANDOM_PREFIX}{i + 1:0{width}d}")
        for i, m in enumerate(random_maneuvers(int(n), seed, cfg, progress=progress))
    ]


def parse_random_spec(spec: str) -> int:
    """N of a ``"random:N"`` spec (ConfigError unless N is an integer >= 1)."""
    try:
        n = int(spec[len("random:") :])
    except ValueError:
        raise ConfigError(f"maneuvers: expected random:N with an integer N, got {spec!r}") from None
    if n < 1:
        raise ConfigError(f"maneuvers: random:N needs an integer N >= 1, got {spec!r}")
    return n


def resolve_maneuvers(
    specs: Iterable[Any],
    seed: int = EVALUATION_SEED,
    random_cfg: RandomManeuverConfig | Mapping | None = None,
    progress=None,
) -> list[ManeuverConfig]:
    """Concrete maneuvers from ``"T"``, ``"Y"``, ``"random:N"`` (:func:`random_set` with
    ``seed``), mappings or ManeuverConfigs; duplicate names are rejected. Shared by the
    evaluation grid and the training's validation set. ``progress(k)`` (optional) is called
    while a ``random:N`` is drawn, k the draws so far of that spec."""
    out: list[ManeuverConfig] = []
    for s in specs:
        if isinstance(s, str) and s.startswith("random:"):
            out.extend(random_set(parse_random_spec(s), seed, random_cfg, progress))
        elif isinstance(s, (ManeuverConfig, Mapping)) or (isinstance(s, str) and s in NAMED):
            out.append(resolve_maneuver(s))
        else:
            raise ConfigError(
                f"maneuvers: each entry must be one of {list(NAMED)}, 'random:N' "
                f"(N an integer >= 1) or a maneuver mapping, got {s!r}"
            )
    names = [m.name for m in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ConfigError(
            f"maneuvers: duplicate maneuver name(s) {dup}; give each maneuver a unique 'name'"
        )
    return out


def resolve_maneuver(
    spec: Any,
    rng: np.random.Generator | None = None,
    x0=None,
    random_cfg: RandomManeuverConfig | Mapping | None = None,
) -> ManeuverConfig:
    """A :class:`ManeuverConfig` from ``"T"``, ``"Y"``, ``"random"`` (needs rng and x0), a mapping
    or a ManeuverConfig."""
    if isinstance(spec, ManeuverConfig):
        return spec
    if isinstance(spec, Mapping):
        return from_dict(ManeuverConfig, spec, "maneuver")
    if spec == "random":
        if rng is None or x0 is None:
            raise ValueError("maneuver='random' needs an rng and the initial end-effector position")
        return random_maneuver(rng, x0, load_random_config(random_cfg))
    if isinstance(spec, str):
        return named_maneuver(spec)
    raise ConfigError(
        f"maneuver: must be 'T', 'Y', 'random', a mapping or a ManeuverConfig, got {spec!r}"
    )


def command(m: ManeuverConfig, t) -> np.ndarray:
    """ẍ_e(t) in {X0} (eq. 126), vectorised over t (returns shape t.shape + (2,))."""
    t = np.asarray(t, dtype=float)
    a = np.where(t < m.T_m, 2 * np.pi / m.T_m**2 * np.sin(2 * np.pi * t / m.T_m), 0.0)
    return a[..., None] * np.asarray(m.d_m)


def relative_offset(m: ManeuverConfig, t) -> np.ndarray:
    """x_e(t) − x_e(0) in {X0}: the double integral of eq. (126) (shape t.shape + (2,))."""
    s = np.clip(np.asarray(t, dtype=float) / m.T_m, 0.0, 1.0)
    f = s - np.sin(2 * np.pi * s) / (2 * np.pi)
    return f[..., None] * np.asarray(m.d_m)
