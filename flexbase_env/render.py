"""``rgb_array`` rendering of ``FlexBase-v1`` with matplotlib's Agg canvas (no pyplot state).

:func:`render_rgb` draws two panels of the current state:

- left, the whole chain in the inertial frame: the flexible base links (SRMS booms, grey), the
  robot links (blue), the joints, the payload at the tip (a marker whose area grows with the
  payload mass);
- right, a zoom on the robot's workspace with the desired inertial end-effector path of the
  whole maneuver (nominal base + commanded relative path of eq. 126, dashed), the desired point at
  the current time, and the actual end-effector trace of the episode (``env._ee_trace``).

A text gives t, the last applied γ and the base energy E_f. The figure, its canvas and artists
are created once per env and cached on ``env._renderer``; each call only updates the artists'
data. Axis limits are fixed per model (the nominal chain plus the robot's reach), so a video
does not jump.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .maneuver import relative_offset
from .params import D_EF, D_GAMMA

#: figure size (inches) and resolution; frames are (FIG_H·DPI, FIG_W·DPI, 3)
FIG_W, FIG_H, DPI = 9.6, 4.8, 100
BASE_COLOUR = "0.45"
ROBOT_COLOUR = "tab:blue"
PAYLOAD_COLOUR = "tab:orange"
DESIRED_COLOUR = "tab:green"
TRACE_COLOUR = "tab:red"
#: samples of the desired path
N_PATH = 200


def payload_marker_size(mass: float) -> float:
    """Marker diameter (points) of the payload: 3 pt without payload, then area ∝ mass
    (≈ 10 pt for trajectory T's 1134 kg, ≈ 7.7 pt for Y's 454 kg)."""
    return 3.0 + 0.22 * float(np.sqrt(max(mass, 0.0)))


def desired_inertial_path(model, maneuver, t=None) -> np.ndarray:
    """Desired inertial end-effector positions (n, 2): the nominal robot-base frame {X0} carrying
    the commanded relative path x_e(0) + (double integral of eq. 126). ``t`` defaults to
    ``N_PATH`` samples over [0, T_m] (the path is constant during the settling period)."""
    if t is None:
        t = np.linspace(0.0, maneuver.T_m, N_PATH)
    origin, phi = model.robot_base_frame(model.reference_configuration)
    rel = model.ee_position_relative(model.theta_initial)[None, :] + relative_offset(
        maneuver, np.atleast_1d(t)
    )
    c, s = np.cos(phi), np.sin(phi)
    R = np.array([[c, -s], [s, c]])
    return origin[None, :] + rel @ R.T


@dataclass
class _Renderer:
    fig: Any
    canvas: Any
    artists: dict
    limits_key: tuple


def _limits(model) -> tuple[tuple[float, float, float, float], tuple[float, float, float, float]]:
    """Fixed (xmin, xmax, ymin, ymax) of the chain panel and of the robot-workspace panel."""
    P = model.joint_positions(model.reference_configuration)
    reach = float(np.sum(model.lengths[2:]))
    origin = P[2]
    pts = np.vstack([P[:3], origin + reach * np.array([[1, 0], [-1, 0], [0, 1], [0, -1]])])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = float(np.max(hi - lo))
    mid = 0.5 * (lo + hi)
    half = 0.5 * span * 1.08
    # the chain panel is square-ish; the zoom panel is the robot's reach disc plus 10 %
    chain = (mid[0] - half, mid[0] + half, mid[1] - half, mid[1] + half)
    r = 1.1 * reach
    zoom = (origin[0] - r, origin[0] + r, origin[1] - r, origin[1] + r)
    return chain, zoom


def _build(env) -> _Renderer:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    model = env.model
    fig = Figure(figsize=(FIG_W, FIG_H), dpi=DPI)
    canvas = FigureCanvasAgg(fig)
    ax_c = fig.add_axes([0.06, 0.09, 0.42, 0.82])
    ax_z = fig.add_axes([0.56, 0.09, 0.42, 0.82])
    (c_lim, z_lim) = _limits(model)
    art: dict[str, Any] = {}
    for name, ax, lim in (("chain", ax_c, c_lim), ("zoom", ax_z, z_lim)):
        ax.set_xlim(lim[0], lim[1])
        ax.set_ylim(lim[2], lim[3])
        ax.set_aspect("equal", adjustable="box")
        ax.grid(True, lw=0.4, alpha=0.5)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        (art[name + "_desired"],) = ax.plot(
            [], [], "--", color=DESIRED_COLOUR, lw=1.4, zorder=5, label="desired EE path"
        )
        (art[name + "_trace"],) = ax.plot(
            [], [], "-", color=TRACE_COLOUR, lw=1.1, zorder=6, label="EE trace"
        )
        (art[name + "_base"],) = ax.plot(
            [], [], "-", color=BASE_COLOUR, lw=4.0, solid_capstyle="round", label="flexible base"
        )
        (art[name + "_robot"],) = ax.plot(
            [], [], "-", color=ROBOT_COLOUR, lw=3.0, solid_capstyle="round", label="robot"
        )
        (art[name + "_joints"],) = ax.plot([], [], "o", color="k", ms=4.0, mfc="w", mew=1.2)
        (art[name + "_target"],) = ax.plot(
            [], [], "+", color=DESIRED_COLOUR, ms=9.0, mew=1.5, zorder=7
        )
        (art[name + "_payload"],) = ax.plot(
            [],
            [],
            "o",
            color=PAYLOAD_COLOUR,
            mec="k",
            mew=0.8,
            alpha=0.8,
            zorder=4,
            label="payload (size ∝ mass)",
        )
    ax_c.set_title("FlexBase: chain (inertial frame)", fontsize=10)
    ax_z.set_title("robot workspace", fontsize=10)
    ax_z.legend(loc="lower left", fontsize=7, framealpha=0.8)
    art["text"] = ax_c.text(
        0.02,
        0.98,
        "",
        transform=ax_c.transAxes,
        va="top",
        ha="left",
        family="monospace",
        fontsize=8,
        bbox=dict(boxstyle="round", fc="w", ec="0.7", alpha=0.85),
    )
    return _Renderer(fig, canvas, art, (id(model.config),))


def render_rgb(env) -> np.ndarray:
    """The current frame of ``env`` (a :class:`~flexbase_env.env.FlexBaseEnv`, after reset) as an
    (H, W, 3) uint8 array."""
    env = getattr(env, "unwrapped", env)
    if env.model is None or env.maneuver is None:
        raise RuntimeError("call reset() before render()")
    model = env.model
    r = getattr(env, "_renderer", None)
    if not isinstance(r, _Renderer) or r.limits_key != (id(model.config),):
        r = _build(env)
        env._renderer = r
    q = env._x[:5]
    P = model.joint_positions(q)  # joints 1..5 and the tip (6x2)
    desired = desired_inertial_path(model, env.maneuver)
    target = desired_inertial_path(model, env.maneuver, env.time)[0]
    trace = np.asarray(env._ee_trace, dtype=float).reshape(-1, 2) if env._ee_trace else P[-1:]
    ms = payload_marker_size(env.maneuver.payload_mass)
    a = r.artists
    for name in ("chain", "zoom"):
        a[name + "_base"].set_data(P[:3, 0], P[:3, 1])
        a[name + "_robot"].set_data(P[2:, 0], P[2:, 1])
        a[name + "_joints"].set_data(P[:5, 0], P[:5, 1])
        a[name + "_payload"].set_data([P[-1, 0]], [P[-1, 1]])
        a[name + "_payload"].set_markersize(ms)
        a[name + "_desired"].set_data(desired[:, 0], desired[:, 1])
        a[name + "_target"].set_data([target[0]], [target[1]])
        a[name + "_trace"].set_data(trace[:, 0], trace[:, 1])
    cfg = env.config
    a["text"].set_text(
        f"t   = {env.time:6.2f} s / {env.n_steps * cfg.dt:.2f} s\n"
        f"γ   = {float(env._diag[D_GAMMA]):.3g}   ({cfg.law}, {cfg.weighting})\n"
        f"E_f = {float(env._diag[D_EF]):.4g} J\n"
        f"maneuver {env.maneuver.name}, payload {env.maneuver.payload_mass:.0f} kg"
    )
    r.canvas.draw()
    return np.asarray(r.canvas.buffer_rgba())[..., :3].copy()
