"""Numbers about the chosen configuration for the README: for trajectories T and Y
under the baseline law (u = 0, the minimum-norm solution), print

- the smallest singular value of the robot Jacobian J along the path (the minimum over the
  episode, the time it occurs, and its value at the start and at the end),
- the base natural frequencies with each maneuver's payload (``model.omega`` in rad/s and Hz,
  robot locked in the initial configuration; also without payload),
- the initial and final end-effector positions, relative to {X0} and inertial, desired and
  actual, and the largest robot joint speed of the baseline run.

    python benchmarks/paths.py
"""

from __future__ import annotations

import numpy as np

from flexbase_env.env import FlexBaseEnv
from flexbase_env.maneuver import relative_offset
from flexbase_env.model import FlexBaseModel


def xy(v) -> str:
    return f"({v[0]:+.4f}, {v[1]:+.4f})"


def report(name: str) -> None:
    env = FlexBaseEnv(maneuver=name, law="baseline")
    obs, info0 = env.reset(seed=0)
    m, model = env.maneuver, env.model
    q0 = model.reference_configuration
    sig = [float(model.jacobian_singular_values(q0[2:])[-1])]
    ts = [0.0]
    peak_thd = 0.0
    while True:
        obs, r, term, trunc, info = env.step(np.array([0.0], np.float32))
        sig.append(float(info["sigma_min_J"]))
        ts.append(float(info["t"]))
        peak_thd = max(peak_thd, float(np.max(np.abs(info["qd"][2:]))))
        if term or trunc:
            break
    sig = np.array(sig)
    k = int(np.argmin(sig))
    q_end = info["q"]
    x_rel0 = model.ee_position_relative(q0[2:])
    x_rel_des_end = x_rel0 + relative_offset(m, m.T_m)
    origin, phi = model.robot_base_frame(q0)
    R = np.array([[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]])
    print(
        f"trajectory {name}: payload {m.payload_mass} kg, d_m {m.d_m} m, T_m {m.T_m} s, "
        f"{env.n_steps} steps of {env.config.dt} s (end: {info['termination_reason'] or 'truncated'})"
    )
    print(
        f"  sigma_min(J) along the path: min {sig[k]:.4f} m at t = {ts[k]:.2f} s; "
        f"start {sig[0]:.4f} m, end {sig[-1]:.4f} m, max {sig.max():.4f} m"
    )
    print(
        f"  base natural frequencies (robot locked at theta0, with payload): "
        f"{model.omega[0]:.3f}, {model.omega[1]:.3f} rad/s = "
        f"{model.omega[0] / (2 * np.pi):.4f}, {model.omega[1] / (2 * np.pi):.4f} Hz"
    )
    print(
        f"  EE in {{X0}}:    start {xy(x_rel0)}  desired end {xy(x_rel_des_end)}  "
        f"actual end {xy(model.ee_position_relative(q_end[2:]))} m"
    )
    print(
        f"  EE inertial:    start {xy(model.ee_position_inertial(q0))}  desired end "
        f"{xy(origin + R @ x_rel_des_end)}  actual end {xy(model.ee_position_inertial(q_end))} m"
    )
    print(
        f"  robot-base frame {{X0}} (nominal): origin {xy(origin)} m, angle {np.degrees(phi):.1f} deg"
    )
    print(
        f"  robot: start {np.degrees(q0[2:]).round(2).tolist()} deg, "
        f"end {np.degrees(q_end[2:]).round(2).tolist()} deg; peak |theta_dot| "
        f"{np.degrees(peak_thd):.1f} deg/s"
    )
    print(
        f"  base deflection at the end {np.degrees(q_end[:2] - model.base_nominal).round(5).tolist()} "
        f"deg; final E_f {info['base_energy']:.4g} J, final inertial tracking error "
        f"{info['tracking_error'] * 1000:.2f} mm; baseline mean E_f {info0['baseline_mean_energy']:.4g} J"
    )


def main() -> None:
    m0 = FlexBaseModel(payload_mass=0.0)
    print(
        f"initial robot configuration {m0.config.robot_initial_deg} deg, nominal base "
        f"{m0.config.base_nominal_deg} deg"
    )
    print(
        f"base natural frequencies without payload: {m0.omega[0]:.3f}, {m0.omega[1]:.3f} rad/s = "
        f"{m0.omega[0] / (2 * np.pi):.4f}, {m0.omega[1] / (2 * np.pi):.4f} Hz"
    )
    for name in ("T", "Y"):
        report(name)


if __name__ == "__main__":
    main()
