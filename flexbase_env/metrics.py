"""Episode metrics of §6 (eqs. 123–125) and their normalisation by the baseline run."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np


@dataclass
class EpisodeRecord:
    """Per-step histories of one episode (row k: after step k, at t = (k+1) Δt). ``T_m`` is the
    maneuver time that bounds the control effort of eq. (125) (None: the whole record)."""

    dt: float
    T_m: float | None = None
    t: list = field(default_factory=list)
    base_energy: list = field(default_factory=list)
    tracking_error: list = field(default_factory=list)
    tau: list = field(default_factory=list)
    tau_sq: list = field(default_factory=list)
    thetad: list = field(default_factory=list)
    thetad_peak: list = field(default_factory=list)
    gamma: list = field(default_factory=list)
    B_norm: list = field(default_factory=list)
    sigma_min_J: list = field(default_factory=list)
    termination_reason: str = ""

    def append(self, info: dict) -> None:
        """Add one step from the env's ``info`` dict."""
        self.t.append(info["t"])
        self.base_energy.append(info["base_energy"])
        self.tracking_error.append(info["tracking_error"])
        self.tau.append(info["tau"])
        tau = np.asarray(info["tau"], dtype=float)
        self.tau_sq.append(info.get("tau_sq", float(tau @ tau)))
        thd = np.asarray(info["qd"][2:], dtype=float)
        self.thetad.append(thd)
        self.thetad_peak.append(info.get("thetad_peak", float(np.max(np.abs(thd)))))
        self.gamma.append(info["gamma"])
        self.B_norm.append(info["B_norm"])
        self.sigma_min_J.append(info["sigma_min_J"])
        if info.get("termination_reason"):
            self.termination_reason = info["termination_reason"]

    def arrays(self) -> dict[str, np.ndarray]:
        """The histories as numpy arrays."""
        out = {
            k: np.asarray(getattr(self, k), dtype=float)
            for k in (
                "t",
                "base_energy",
                "tracking_error",
                "gamma",
                "B_norm",
                "sigma_min_J",
                "tau_sq",
                "thetad_peak",
            )
        }
        out["tau"] = np.asarray(self.tau, dtype=float).reshape(-1, 3)
        out["thetad"] = np.asarray(self.thetad, dtype=float).reshape(-1, 3)
        return out


@dataclass(frozen=True)
class EpisodeMetrics:
    """Performance figures of one episode.

    ``e`` mean RSS inertial tracking error over the episode (eq. 124, m); ``CE`` control effort,
    eq. (125): the mean of τᵀτ over the maneuver [0, T_m] (N²m²; the steps that start before
    T_m); ``CE_episode`` the same mean over the whole episode (maneuver + settling);
    ``peak_speed`` largest robot joint speed over the whole episode [0, duration] (deg/s, the
    ends of every control period); ``Ef_peak``,
    ``Ef_final``, ``Ef_integral`` (J, J, J·s) the base energy E_f (eq. 70); ``unstable`` whether
    the episode ended by instability, at ``t_unstable`` (s, NaN if stable).
    """

    e: float
    CE: float
    CE_episode: float
    peak_speed: float
    Ef_peak: float
    Ef_final: float
    Ef_integral: float
    Ef_mean: float
    unstable: bool
    t_unstable: float
    termination_reason: str
    n_steps: int

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


#: figures that the thesis normalises by the baseline run, plus the base-energy figures
NORMALISED = (
    "e",
    "CE",
    "CE_episode",
    "peak_speed",
    "Ef_peak",
    "Ef_final",
    "Ef_integral",
    "Ef_mean",
)


def episode_metrics(record: EpisodeRecord) -> EpisodeMetrics:
    """Metrics of one recorded episode (eqs. 123–125)."""
    a = record.arrays()
    n = len(a["t"])
    if n == 0:
        raise ValueError("episode_metrics: the record has no steps")
    ef = a["base_energy"]
    unstable = bool(record.termination_reason)
    tau_sq = a["tau_sq"]
    if record.T_m is not None:
        # row k covers [t_k - Δt, t_k): keep the steps that start inside [0, T_m)
        tau_sq = tau_sq[a["t"] - record.dt < record.T_m - 1e-9 * record.dt]
    return EpisodeMetrics(
        e=float(np.mean(a["tracking_error"])),
        CE=float(np.mean(tau_sq)),
        CE_episode=float(np.mean(a["tau_sq"])),
        peak_speed=float(np.rad2deg(np.max(a["thetad_peak"]))),
        Ef_peak=float(np.max(ef)),
        Ef_final=float(ef[-1]),
        Ef_integral=float(np.sum(ef) * record.dt),
        Ef_mean=float(np.mean(ef)),
        unstable=unstable,
        t_unstable=float(a["t"][-1]) if unstable else float("nan"),
        termination_reason=record.termination_reason,
        n_steps=n,
    )


def normalise(m: EpisodeMetrics, baseline: EpisodeMetrics) -> dict[str, float]:
    """Each figure of :data:`NORMALISED` divided by the baseline's (the thesis' normalisation):
    values above one are worse than the baseline."""
    out = {}
    for k in NORMALISED:
        b = getattr(baseline, k)
        out[f"{k}_norm"] = float(getattr(m, k) / b) if b != 0 else float("nan")
    return out
