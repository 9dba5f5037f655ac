"""``flexbase reproduce``: the thesis' studies per named profile, claim by claim.

A *profile* (``configs/profiles/<name>.yaml``) is a set of documented config values: env
overrides (e.g. ``wrench_metric``, ``control_dt``), per-maneuver overrides of T and Y (e.g.
``payload_inertia``) and model overrides (e.g. ``base_nominal_deg``). For each profile the
command runs, through the evaluation harness (parallel workers, one cached JSON per run under
``<out>/runs/``, so a rerun only simulates what is missing):

1. the fixed-weight study (§6): baseline + {GPM, MM1, RPA-DE, RW-DE} × 10 γ × W1–W3 on T, Y;
3. the sensitivity of e, CE and peak joint speed to γ with the stability boundary (Figs 17–22);
5. the fuzzy study (§7.3): Table V's cases at 145/135/90/45 °/s with W1 and W3 against the
   baseline and fixed γ = 1e-5, 1e-2, 5e-2, and the analogue of Table VI;
6. a robustness scan: the key comparisons over seeded feasible poses (θ0 and nominal base
   angles; feasible = T and Y both stay non-singular under the baseline), per-claim fractions;

and directly (a handful of cheap episodes, not cached) the time histories of

2. Figures 11–16 (E_f(t) per law at γ = 1e-5 and 1e-2, peak joint speed, dE_r/dt);
4. Figures 23, 24 (‖B‖ and the desired control torque, a stable and an unstable run).

Outputs: ``<out>/<profile>/*.md|csv|png`` and ``<out>/findings.md`` (one row per finding of
§6–§8 with our number per profile and a mechanical verdict: holds on every maneuver it is
stated for → reproduced, on some → partly, on none → not).
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections import OrderedDict
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from flexbase.configs import CONFIG_DIR

from flexbase_env.config import (
    ConfigError,
    ManeuverConfig,
    ModelConfig,
    check_env_overrides,
    from_dict,
    read_yaml,
    to_dict,
)

from .pool import run_grid
from .report import CSV_COLUMNS, fmt, markdown_table, metric_rows, write_csv
from .spec import AXES, RunSpec, resolve_spec
from .study import STUDY_LAWS, STUDY_WEIGHTINGS, THESIS_GAMMAS, fixed_name, study_tables
from .supervisor_spec import BASELINE, ResolvedSupervisor, resolve_supervisor

PROFILE_DIR = CONFIG_DIR / "profiles"
#: "defaults" (the package defaults, FlexBase-v1) equals "thesis" and is not run twice; "v0"
#: is FlexBase-v0's settings (the defaults up to 0.1.0)
DEFAULT_PROFILES: tuple[str, ...] = ("v0", "thesis", "thesis_coupled", "thesis_fit")
#: profiles that get the robustness scan by default (the scan is the expensive part)
DEFAULT_SCAN_PROFILES: tuple[str, ...] = ("v0", "thesis")
FUZZY_CASES: tuple[int, ...] = (1, 2, 3, 4)
FUZZY_LIMITS: tuple[float, ...] = (145.0, 135.0, 90.0, 45.0)
FUZZY_FIXED: tuple[float, ...] = (1e-5, 1e-2, 5e-2)
#: Table VI (App. H, trajectory Y, RW-DE): ranges of the normalised e, CE and peak joint speed
TABLE6 = {"e_norm": (0.65, 0.97), "CE_norm": (1.4, 3.4), "peak_speed_norm": (0.29, 0.99)}
#: pose ranges of the robustness scan (deg): θ0 uniform per joint, base nominal angles around
#: the default (60, −100)
SCAN_THETA_DEG = (-150.0, 150.0)
SCAN_BASE_DEG = ((30.0, 90.0), (-130.0, -70.0))
#: feasible pose: both maneuvers complete under the baseline with σ_min(J) above this (m)
SCAN_SIGMA_MIN = 0.05


# ------------------------------------------------------------------------------ profiles
@dataclasses.dataclass(frozen=True)
class Profile:
    """A named set of config values (see module doc)."""

    name: str
    description: str
    env: Mapping[str, Any]
    maneuvers: Mapping[str, Mapping[str, Any]]
    model: Mapping[str, Any]

    def maneuver(self, name: str, **extra: Any) -> ManeuverConfig:
        """Trajectory T or Y with the profile's overrides (and ``extra``)."""
        from flexbase_env.maneuver import named_maneuver

        data = {**to_dict(named_maneuver(name)), **self.maneuvers.get(name, {}), **extra}
        return from_dict(ManeuverConfig, data, f"profile {self.name}: maneuvers.{name}")

    def model_config(self, **extra: Any) -> ModelConfig:
        """The model config with the profile's overrides (and ``extra``)."""
        from flexbase_env.config import load_model_config

        data = {**to_dict(load_model_config()), **self.model, **extra}
        return from_dict(ModelConfig, data, f"profile {self.name}: model")


def load_profile(name: str) -> Profile:
    """``configs/profiles/<name>.yaml`` (or a YAML path), validated."""
    p = Path(name)
    path = p if p.suffix in (".yaml", ".yml") else PROFILE_DIR / f"{name}.yaml"
    if not path.is_file():
        avail = sorted(x.stem for x in PROFILE_DIR.glob("*.yaml"))
        raise ConfigError(f"profile {name!r}: no such profile; available: {avail}")
    data = read_yaml(path, f"profile {name}")
    allowed = {"description", "env", "maneuvers", "model"}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ConfigError(f"profile {name}: unknown key(s) {unknown}; allowed: {sorted(allowed)}")
    mans = data.get("maneuvers") or {}
    bad = sorted(set(mans) - {"T", "Y"})
    if bad:
        raise ConfigError(f"profile {name}: maneuvers: keys must be T or Y, got {bad}")
    env = check_env_overrides(
        f"profile {name}: env",
        data.get("env") or {},
        AXES,
        "a profile sets the env settings, not the grid axes",
    )
    prof = Profile(
        path.stem, str(data.get("description", "")), env, dict(mans), dict(data.get("model") or {})
    )
    for m in ("T", "Y"):
        prof.maneuver(m)  # validate
    prof.model_config()
    return prof


# ------------------------------------------------------------------------------ specs
def _with_model(spec: RunSpec, model: ModelConfig) -> RunSpec:
    """The run spec on another model config (its key and group follow)."""
    return dataclasses.replace(spec, model_config=model)


def _fuzzy_supervisor(case: int, limit: float) -> ResolvedSupervisor:
    sup = resolve_supervisor(f"fuzzy_case{case}")
    cfg = dict(sup.config, speed_limit_deg_s=float(limit))
    return ResolvedSupervisor(f"fuzzy_case{case}@{limit:g}", cfg, {})


class SpecSet:
    """Resolved specs of one profile, addressed by (maneuver, law, weighting, supervisor)."""

    def __init__(self, profile: Profile, model: ModelConfig | None = None) -> None:
        self.profile = profile
        self.model = model if model is not None else profile.model_config()
        self.specs: OrderedDict[str, RunSpec] = OrderedDict()
        self._sups: dict[str, ResolvedSupervisor] = {}

    def _sup(self, name: str) -> ResolvedSupervisor:
        if name not in self._sups:
            if "@" in name:
                c, lim = name[len("fuzzy_case") :].split("@")
                self._sups[name] = _fuzzy_supervisor(int(c), float(lim))
            else:
                self._sups[name] = resolve_supervisor(name)
        return self._sups[name]

    def add(
        self,
        man: ManeuverConfig,
        law: str,
        weighting: str,
        sup: str,
        env: Mapping[str, Any] | None = None,
    ) -> None:
        """Add a run and its maneuver's baseline (same env settings)."""
        env = {**self.profile.env, **(env or {})}
        base = _with_model(resolve_spec(BASELINE, man, BASELINE, "W1", env), self.model)
        self.specs.setdefault(base.key, base)
        if law != BASELINE:
            s = _with_model(resolve_spec(self._sup(sup), man, law, weighting, env), self.model)
            self.specs.setdefault(s.key, s)


def fixed_study_specs(ss: SpecSet, mans: Sequence[ManeuverConfig]) -> None:
    for m in mans:
        for law in STUDY_LAWS:
            for w in STUDY_WEIGHTINGS:
                for g in THESIS_GAMMAS:
                    ss.add(m, law, w, fixed_name(g))


def fuzzy_study_specs(ss: SpecSet, mans: Sequence[ManeuverConfig]) -> None:
    """Table V cases × speed limits (the limit is the supervisor's x* and the env's θ̇_max,
    used by W3) and the fixed γ of Figure 28 at 135 °/s."""
    for m in mans:
        for w in ("W1", "W3"):
            for lim in FUZZY_LIMITS:
                for c in FUZZY_CASES:
                    ss.add(
                        m, "rw_de", w, f"fuzzy_case{c}@{lim:g}", {"joint_speed_limit_deg_s": lim}
                    )
            for g in FUZZY_FIXED:
                ss.add(m, "rw_de", w, fixed_name(g), {"joint_speed_limit_deg_s": 135.0})


#: the runs of the robustness scan, per maneuver: (law, weighting, supervisor)
SCAN_RUNS: tuple[tuple[str, str, str], ...] = (
    ("gpm", "W1", "fixed_1e-5"),
    ("rw_de", "W1", "fixed_1e-5"),
    ("rw_de", "W1", "fixed_1e-2"),
    ("rw_de", "W1", "fixed_5e-2"),
    ("rw_de", "W1", "fixed_0.1"),
    ("rw_de", "W1", "fixed_1.0"),
    ("mm1", "W1", "fixed_1e-5"),
    ("mm1", "W1", "fixed_0.1"),
    ("rpa_de", "W1", "fixed_1e-5"),
    ("rw_de", "W3", "fixed_0.1"),
    *(("rw_de", "W1", f"fuzzy_case{c}@135") for c in FUZZY_CASES),
)


def scan_poses(n: int, seed: int, profile: Profile) -> list[dict[str, Any]]:
    """``n`` seeded feasible poses ``{theta0_deg, base_deg, tried}``: θ0 uniform in
    :data:`SCAN_THETA_DEG` per joint, nominal base angles uniform in :data:`SCAN_BASE_DEG`;
    feasible = T and Y both complete under the baseline (the profile's settings) with
    σ_min(J) ≥ :data:`SCAN_SIGMA_MIN` and the straight path inside the workspace band."""
    from flexbase_env.config import load_env_config
    from flexbase_env.maneuver import path_reachable
    from flexbase_env.model import FlexBaseModel
    from flexbase_env.params import D_SIGMA, N_DIAG, P_LAW
    from flexbase_env.simulator import OK, episode_params, run_episode

    rng = np.random.default_rng(seed)
    env_cfg = load_env_config(None, law="baseline", **profile.env)
    out: list[dict[str, Any]] = []
    tried = 0
    while len(out) < n:
        tried += 1
        if tried > 200 * n:
            raise RuntimeError(f"scan_poses: found only {len(out)} feasible poses in {tried} draws")
        th = [float(x) for x in np.round(rng.uniform(*SCAN_THETA_DEG, 3), 1)]
        qb = [float(round(rng.uniform(*r), 1)) for r in SCAN_BASE_DEG]
        mcfg = profile.model_config(base_nominal_deg=qb)
        ok = True
        for name in ("T", "Y"):
            man = profile.maneuver(name, robot_initial_deg=th)
            mdl = FlexBaseModel(mcfg, man.payload_mass, th, man.payload_inertia)
            if not path_reachable(mdl.ee_position_relative(mdl.theta_initial), np.asarray(man.d_m)):
                ok = False
                break
            prm = episode_params(mdl, man, env_cfg)
            prm[P_LAW] = 0.0
            n_steps = int(round(env_cfg.duration_factor * man.T_m / env_cfg.dt))
            hist = np.zeros((n_steps, N_DIAG))
            x = np.concatenate([mdl.reference_configuration, np.zeros(5)])
            k, st = run_episode(
                prm,
                x,
                n_steps,
                0.0,
                np.deg2rad(env_cfg.hard_speed_limit_deg_s),
                SCAN_SIGMA_MIN,
                hist,
            )
            if st != OK or k < n_steps or hist[:k, D_SIGMA].min() < SCAN_SIGMA_MIN:
                ok = False
                break
        if ok:
            out.append({"theta0_deg": th, "base_deg": qb, "tried": tried})
    return out


# ------------------------------------------------------------------------------ rows
def _index(rows: Sequence[Mapping[str, Any]]) -> dict[tuple, Mapping[str, Any]]:
    return {(r["maneuver"], r["law"], r["weighting"], r["supervisor"]): r for r in rows}


def _rows_for(results_by_key: Mapping[str, dict], specs: Mapping[str, RunSpec]) -> list[dict]:
    res = [results_by_key[k] for k in specs if k in results_by_key]
    return metric_rows(res)


def _stable(r) -> bool | None:
    return None if r is None else not r["unstable"]


def _val(r, k):
    return None if r is None or r.get(k) is None else float(r[k])


def _spearman(x, y) -> float:
    if len(x) < 3:
        return float("nan")
    rx = np.argsort(np.argsort(x))
    ry = np.argsort(np.argsort(y))
    return float(np.corrcoef(rx, ry)[0, 1])


# ------------------------------------------------------------------------------ findings
#: (id, section/figure, the thesis' statement)
FINDINGS: tuple[tuple[str, str, str], ...] = (
    (
        "F1",
        "§6.1, Fig. 11",
        "GPM gives virtually no energy reduction at small γ (u → 0, the baseline)",
    ),
    (
        "F2",
        "§6.1, Fig. 11",
        "RW-DE and MM1 give nearly identical results (the G term is negligible)",
    ),
    ("F3", "§6.1, Fig. 11", "γ = 1e-5, T: RPA-DE goes unstable"),
    (
        "F4",
        "§6.1, Fig. 11",
        "γ = 1e-5, T: RW-DE and MM1 stay stable and reduce the base energy most",
    ),
    ("F5", "§6.1, Figs 12, 13", "γ = 1e-5, Y: RW-DE and MM1 go unstable"),
    (
        "F6",
        "§6.1-6.2, Figs 14, 15",
        "γ = 1e-2 stabilises RW-DE on Y (W1, W2, W3) with less base energy than the baseline (W1)",
    ),
    ("F7", "§6.2, Fig. 15, App. G", "W3 absorbs more base energy than W1 and W2, regardless of γ"),
    ("F8", "§6.2, Fig. 16, App. G", "W3 keeps the peak joint speed lower"),
    ("F9", "§6.2, Figs 17, 18", "the tracking error grows with γ (MM1, RPA-DE, RW-DE)"),
    ("F10", "§6.2, Figs 17-22", "at γ = 1 the four laws perform the same"),
    ("F11", "§6.2, Figs 19, 20", "the control effort falls with γ (MM1, RPA-DE, RW-DE)"),
    ("F12", "§6.2, Figs 19, 20", "at γ = 1 the normalised control effort is much less than 1"),
    (
        "F13",
        "§6.3, Figs 23, 24",
        "instability is preceded by a sharp drop of ‖B‖ and a rise of the desired control torque",
    ),
    ("F14", "§7.3, Fig. 28", "fixed γ = 1e-5 unstable, 1e-2 and 5e-2 stable (W1, 135 °/s)"),
    (
        "F15",
        "§7.3, Fig. 28",
        "the fuzzy supervisor is stable, its base energy between fixed γ = 1e-2 and 5e-2 (W1, 135 °/s)",
    ),
    (
        "F16",
        "§7.3, Fig. 28",
        "a larger truth factor gives less base energy (case 1 > 2 > 3; W1, 135 °/s)",
    ),
    (
        "F17",
        "§7.3, Figs 27, 28",
        "a larger rate factor gives less base energy (case 4 < case 3; W1, 135 °/s)",
    ),
    (
        "F18",
        "§7.3, Fig. 30a",
        "with the fuzzy supervisor W1 damps the base better than W3, W3 keeps lower peak speeds (135 °/s)",
    ),
    ("F19", "§7.3, Fig. 30b", "at a 45 °/s limit very little energy is dissipated (W3)"),
    (
        "F20",
        "App. H, Table VI",
        "fuzzy on Y (RW-DE): e 0.65-0.97, CE 1.4-3.4, peak speed 0.29-0.99 of the baseline",
    ),
)


def _holds(per_man: Mapping[str, bool | None]) -> str:
    vals = [v for v in per_man.values() if v is not None]
    if not vals:
        return "n/a"
    if all(vals) and len(vals) == len(per_man):
        return "reproduced"
    return "partly" if any(vals) else "not"


def _energy(r):
    return _val(r, "Ef_integral_norm")


def _etxt(r) -> str:
    """E_f∫ of a row as text: ``U`` if unstable, empty if missing."""
    if r is None:
        return ""
    return "U" if r["unstable"] else fmt(_energy(r), 3)


def fixed_findings(ix, mans=("T", "Y")) -> dict[str, tuple[str, dict]]:
    """F1–F12 from the fixed-weight rows: {id: (text, {maneuver: holds})}."""
    out: dict[str, tuple[str, dict]] = {}
    g = fixed_name

    def row(m, law, w, gamma):
        return ix.get((m, law, w, g(gamma)))

    e_txt = _etxt

    # F1
    hv, tx = {}, []
    for m in mans:
        r = row(m, "gpm", "W1", 1e-5)
        v = _energy(r)
        hv[m] = None if v is None else abs(v - 1.0) <= 0.02
        tx.append(f"{m}: {e_txt(r)}")
    out["F1"] = ("GPM/W1 γ=1e-5 E_f∫: " + ", ".join(tx), hv)
    # F2
    hv, tx = {}, []
    for m in mans:
        d, same, n = 0.0, 0, 0
        for w in STUDY_WEIGHTINGS:
            for gm in THESIS_GAMMAS:
                a, b = row(m, "mm1", w, gm), row(m, "rw_de", w, gm)
                if a is None or b is None:
                    continue
                n += 1
                same += a["unstable"] == b["unstable"]
                if not a["unstable"] and not b["unstable"]:
                    d = max(d, abs(_energy(a) - _energy(b)))
        hv[m] = same == n and d <= 0.05 if n else None
        tx.append(f"{m}: max abs ΔE_f∫ {d:.3f}, same stability {same}/{n}")
    out["F2"] = ("MM1 vs RW-DE over γ × W: " + "; ".join(tx), hv)
    # F3-F5
    r = row("T", "rpa_de", "W1", 1e-5)
    out["F3"] = (f"RPA-DE/W1 T: {e_txt(r)}", {"T": None if r is None else bool(r["unstable"])})
    hv, tx = {}, []
    for law in ("rw_de", "mm1"):
        r = row("T", law, "W1", 1e-5)
        gp = _energy(row("T", "gpm", "W1", 1e-5))
        ok = None if r is None else (not r["unstable"] and _energy(r) < min(1.0, gp or 1.0))
        hv[f"T {law}"] = ok
        tx.append(f"{law} {e_txt(r)}")
    out["F4"] = ("T, W1, γ=1e-5 E_f∫: " + ", ".join(tx), hv)
    hv, tx = {}, []
    for law in ("rw_de", "mm1"):
        r = row("Y", law, "W1", 1e-5)
        hv[f"Y {law}"] = None if r is None else bool(r["unstable"])
        tx.append(f"{law} {e_txt(r)}")
    out["F5"] = ("Y, W1, γ=1e-5: " + ", ".join(tx), hv)
    # F6
    hv, tx = {}, []
    for w in STUDY_WEIGHTINGS:
        r = row("Y", "rw_de", w, 1e-2)
        hv[f"Y {w}"] = (
            None if r is None else (not r["unstable"] and (w != "W1" or _energy(r) < 1.0))
        )
        tx.append(f"{w} {e_txt(r)}")
    out["F6"] = ("RW-DE Y γ=1e-2 E_f∫: " + ", ".join(tx), hv)
    # F7, F8 over (law, γ) with W1, W2, W3 all stable
    for fid, key, test in (
        ("F7", "Ef_integral_norm", lambda w1, w2, w3: w3 > w1 and w3 > w2),
        ("F8", "peak_speed_norm", lambda w1, w2, w3: w3 < w1),
    ):
        hv, tx = {}, []
        for m in mans:
            k = n = 0
            for law in STUDY_LAWS:
                for gm in THESIS_GAMMAS:
                    if gm == 1e-5 and law == "gpm":
                        continue
                    rs = [row(m, law, w, gm) for w in STUDY_WEIGHTINGS]
                    if any(x is None or x["unstable"] for x in rs):
                        continue
                    n += 1
                    k += bool(test(*(_val(x, key) for x in rs)))
            hv[m] = (k / n >= 0.8) if n else None
            tx.append(f"{m}: {k}/{n}")
        out[fid] = ("(law, γ) pairs, all W stable, where it holds: " + ", ".join(tx), hv)
    # F9, F11: rank correlation with γ over the stable runs (W1)
    for fid, key, sign in (("F9", "e_norm", 1), ("F11", "CE_norm", -1)):
        hv, tx = {}, []
        for m in mans:
            for law in ("mm1", "rpa_de", "rw_de"):
                pts = [(gm, _val(row(m, law, "W1", gm), key)) for gm in THESIS_GAMMAS]
                pts = [(a, b) for a, b in pts if b is not None]
                rho = _spearman([a for a, _ in pts], [b for _, b in pts])
                hv[f"{m} {law}"] = None if math.isnan(rho) else sign * rho > 0.5
                tx.append(f"{m} {law} ρ={rho:+.2f} ({len(pts)} stable)")
        out[fid] = ("Spearman ρ(γ, " + key + "), W1: " + "; ".join(tx), hv)
    # F10
    hv, tx = {}, []
    for m in mans:
        vals = [_energy(row(m, law, "W1", 1.0)) for law in STUDY_LAWS]
        vals = [v for v in vals if v is not None]
        spread = max(vals) - min(vals) if len(vals) == len(STUDY_LAWS) else float("nan")
        hv[m] = None if math.isnan(spread) else spread < 1e-6
        tx.append(f"{m}: spread {spread:.1e}")
    out["F10"] = ("E_f∫ across laws at γ=1, W1: " + ", ".join(tx), hv)
    # F12
    hv, tx = {}, []
    for m in mans:
        v = _val(row(m, "rw_de", "W1", 1.0), "CE_norm")
        hv[m] = None if v is None else v < 0.8
        tx.append(f"{m}: {fmt(v, 3)}")
    out["F12"] = ("CE_norm at γ=1 (RW-DE, W1): " + ", ".join(tx), hv)
    return out


def fuzzy_findings(ix, mans=("T", "Y")) -> dict[str, tuple[str, dict]]:
    """F14–F20 from the fuzzy-study rows."""
    out: dict[str, tuple[str, dict]] = {}

    def fz(m, w, c, lim=135):
        return ix.get((m, "rw_de", w, f"fuzzy_case{c}@{lim:g}"))

    def fx(m, w, gm):
        return ix.get((m, "rw_de", w, fixed_name(gm)))

    hv, tx = {}, []
    for m in mans:
        st = [_stable(fx(m, "W1", gm)) for gm in FUZZY_FIXED]
        hv[m] = None if None in st else st == [False, True, True]
        tx.append(f"{m}: " + "/".join("stable" if s else "U" for s in st))
    out["F14"] = ("fixed 1e-5/1e-2/5e-2: " + ", ".join(tx), hv)
    hv, tx = {}, []
    for m in mans:
        e = [_energy(fz(m, "W1", c)) for c in FUZZY_CASES]
        stable = all(_stable(fz(m, "W1", c)) for c in FUZZY_CASES)
        lo, hi = _energy(fx(m, "W1", 5e-2)), _energy(fx(m, "W1", 1e-2))
        if lo is None or hi is None or None in e:
            hv[m] = False if not stable else None
            tx.append(
                f"{m}: fuzzy {'stable' if stable else 'U'}, fixed 1e-2/5e-2 "
                f"{fmt(hi, 3) if hi is not None else 'U'}/{fmt(lo, 3) if lo is not None else 'U'}"
            )
        else:
            a, b = min(lo, hi), max(lo, hi)
            hv[m] = stable and all(a <= x <= b for x in e)
            tx.append(
                f"{m}: fuzzy {fmt(min(e), 3)}–{fmt(max(e), 3)} vs fixed {fmt(hi, 3)}/{fmt(lo, 3)}"
            )
    out["F15"] = ("E_f∫ (W1, 135 °/s): " + "; ".join(tx), hv)
    hv, tx = {}, []
    for m in mans:
        e = [_energy(fz(m, "W1", c)) for c in (1, 2, 3)]
        hv[m] = None if None in e else e[0] > e[1] > e[2]
        tx.append(f"{m}: " + " / ".join(_etxt(fz(m, "W1", c)) for c in (1, 2, 3)))
    out["F16"] = ("E_f∫ cases 1/2/3: " + "; ".join(tx), hv)
    hv, tx = {}, []
    for m in mans:
        e3, e4 = _energy(fz(m, "W1", 3)), _energy(fz(m, "W1", 4))
        hv[m] = None if e3 is None or e4 is None else e4 < e3
        tx.append(f"{m}: {_etxt(fz(m, 'W1', 3))} / {_etxt(fz(m, 'W1', 4))}")
    out["F17"] = ("E_f∫ case 3 / case 4: " + "; ".join(tx), hv)
    hv, tx = {}, []
    for m in mans:
        k = n = 0
        pk = {w: [_val(fz(m, w, c), "peak_speed") for c in FUZZY_CASES] for w in ("W1", "W3")}
        for c in FUZZY_CASES:
            a, b = fz(m, "W1", c), fz(m, "W3", c)
            if a is None or b is None or a["unstable"] or b["unstable"]:
                continue
            n += 1
            k += _energy(a) < _energy(b) and _val(b, "peak_speed") < _val(a, "peak_speed")
        hv[m] = (k == n) if n else None
        rng = {w: f"{min(v):.0f}–{max(v):.0f}" if None not in v else "U" for w, v in pk.items()}
        tx.append(f"{m}: {k}/{n} cases; peak °/s W1 {rng['W1']}, W3 {rng['W3']}")
    out["F18"] = ("W1 less energy and W3 lower peak: " + "; ".join(tx), hv)
    hv, tx = {}, []
    for m in mans:
        e = [_energy(fz(m, "W3", c, 45)) for c in FUZZY_CASES]
        hv[m] = None if None in e else min(e) >= 0.9
        tx.append(f"{m}: " + " / ".join(_etxt(fz(m, "W3", c, 45)) for c in FUZZY_CASES))
    out["F19"] = ("E_f∫ W3 at 45 °/s, cases 1-4: " + "; ".join(tx), hv)
    pts, inside = table6_points(ix, "Y")
    out["F20"] = (
        f"Y: {inside}/{len(pts)} fuzzy points (4 cases × 4 limits × W1, W3) inside all three "
        f"ranges; e {_range(pts, 'e_norm')}, CE {_range(pts, 'CE_norm')}, peak "
        f"{_range(pts, 'peak_speed_norm')}",
        {"Y": inside > 0 if pts else None},
    )
    return out


def _range(pts, k):
    v = [p[k] for p in pts if p.get(k) is not None]
    return f"{min(v):.2f}–{max(v):.2f}" if v else "n/a"


def table6_points(ix, man: str = "Y") -> tuple[list[dict], int]:
    """The 32 fuzzy points of Table VI's grid on ``man`` and how many lie inside its ranges."""
    pts = []
    for w in ("W1", "W3"):
        for lim in FUZZY_LIMITS:
            for c in FUZZY_CASES:
                r = ix.get((man, "rw_de", w, f"fuzzy_case{c}@{lim:g}"))
                if r is None:
                    continue
                p = {
                    "W": w,
                    "limit": lim,
                    "case": c,
                    "unstable": r["unstable"],
                    **{k: _val(r, k) for k in TABLE6},
                }
                p["inside"] = (not r["unstable"]) and all(
                    p[k] is not None and lo <= p[k] <= hi for k, (lo, hi) in TABLE6.items()
                )
                pts.append(p)
    return pts, sum(p["inside"] for p in pts)


# ------------------------------------------------------------------------------ traces
def trace(profile: Profile, man: str, law: str, weighting: str, gamma: float) -> dict[str, Any]:
    """One fixed-γ episode with the histories of Figures 11–16, 23 and 24: E_f, the robot's
    ½θ̇ᵀθ̇ (eq. 128) and its rate, max |θ̇_i|, ‖B‖ and the desired control torque on the base
    ‖T_des‖ = ‖M_pθ θ̈_p + h_p‖ (eq. 139, the load RW-DE cancels)."""
    import gymnasium as gym

    from flexbase_env.maneuver import command

    m = profile.maneuver(man)
    env = gym.make(
        "FlexBase-v1",
        maneuver=m,
        law=law,
        weighting=weighting,
        model=profile.model_config(),
        **profile.env,
    )
    env.reset()
    u = env.unwrapped
    mdl = u.model
    t, ef, er, pk, bn, td = [], [], [], [], [], []
    info: dict = {"termination_reason": ""}
    for k in range(u.n_steps):
        q, qd = u.q, u.qd
        th, thd = q[2:], qd[2:]
        xdd = command(m, k * u.config.dt)
        thdd_p = mdl.jacobian_pinv(th) @ (xdd - mdl.robot_jacobian_rate(th, thd) @ thd)
        M = mdl.mass_matrix(q)
        td.append(float(np.linalg.norm(M[:2, 2:] @ thdd_p + mdl.bias_forces(q, qd)[:2])))
        _obs, _r, term, trunc, info = env.step([gamma])
        t.append(info["t"])
        ef.append(info["base_energy"])
        er.append(0.5 * float(info["qd"][2:] @ info["qd"][2:]))
        pk.append(float(np.rad2deg(np.max(np.abs(info["qd"][2:])))))
        bn.append(info["B_norm"])
        if term or trunc:
            break
    t = np.asarray(t)
    er = np.asarray(er)
    return {
        "t": t,
        "E_f": np.asarray(ef),
        "E_r": er,
        "dE_r": np.gradient(er, t) if len(t) > 1 else np.zeros_like(er),
        "peak": np.asarray(pk),
        "B_norm": np.asarray(bn),
        "T_des": np.asarray(td),
        "unstable": bool(info["termination_reason"]),
        "gamma": gamma,
        "law": law,
        "weighting": weighting,
        "maneuver": man,
    }


def b_drop_finding(profile: Profile) -> tuple[str, dict, list[dict]]:
    """F13: RW-DE/W1 at γ = 1e-5 (the thesis' unstable case) against the same law at γ = 0.1,
    per maneuver: ‖B‖ at the end over ‖B‖ at the start, ‖T_des‖ peak over the stable run's."""
    hv, tx, traces = {}, [], []
    for man in ("T", "Y"):
        bad = trace(profile, man, "rw_de", "W1", 1e-5)
        good = trace(profile, man, "rw_de", "W1", 0.1)
        traces += [bad, good]
        if not bad["unstable"]:
            hv[man] = None
            tx.append(f"{man}: γ=1e-5 stable")
            continue
        n = len(bad["t"])
        tail = slice(max(0, int(0.8 * n)), n)
        b_ratio = float(np.min(bad["B_norm"][tail]) / bad["B_norm"][0])
        t_ratio = float(np.max(bad["T_des"]) / np.max(good["T_des"]))
        hv[man] = b_ratio < 0.7 and t_ratio > 1.5
        tx.append(
            f"{man}: min ‖B‖ before failure / ‖B‖(0) = {b_ratio:.2f}, peak ‖T_des‖ / "
            f"stable run's = {t_ratio:.2f}"
        )
    return "; ".join(tx), hv, traces


# ------------------------------------------------------------------------------ plots
def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def plot_traces(traces: Sequence[Mapping], path: Path, title: str) -> Path:
    plt = _plt()
    keys = (
        ("E_f", "E_f (J)"),
        ("peak", "max |θ̇_i| (deg/s)"),
        ("dE_r", "dE_r/dt (rad²/s³)"),
        ("B_norm", "‖B‖"),
        ("T_des", "‖T_des‖ (N·m)"),
    )
    fig, axes = plt.subplots(len(keys), 1, figsize=(8, 11), sharex=True)
    for tr in traces:
        lab = f"{tr['maneuver']} {tr['law']} {tr['weighting']} γ={tr['gamma']:g}" + (
            " (U)" if tr["unstable"] else ""
        )
        for ax, (k, _) in zip(axes, keys, strict=True):
            ax.plot(tr["t"], tr[k], lw=1.1, label=lab)
    for ax, (_, yl) in zip(axes, keys, strict=True):
        ax.set_ylabel(yl, fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[0].set_yscale("symlog", linthresh=1.0)
    axes[0].legend(fontsize=6, ncol=2)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def plot_sensitivity(rows: Sequence[Mapping], man: str, path: Path, profile: str) -> Path:
    """Figures 17–22 / G1–G3: e, CE and peak speed (normalised) against γ per law and W; an
    unstable run is an ``x`` on the axis; the stability boundary (smallest γ from which every
    larger γ is stable) is a vertical dotted line."""
    plt = _plt()
    ix = _index(rows)
    keys = ("e_norm", "CE_norm", "peak_speed_norm")
    fig, axes = plt.subplots(len(keys), 3, figsize=(13, 9), sharex=True)
    for j, w in enumerate(STUDY_WEIGHTINGS):
        for law in STUDY_LAWS:
            rs = [ix.get((man, law, w, fixed_name(g))) for g in THESIS_GAMMAS]
            st = [r is not None and not r["unstable"] for r in rs]
            bound = next((THESIS_GAMMAS[i] for i in range(len(st)) if all(st[i:])), None)
            for i, k in enumerate(keys):
                ax = axes[i, j]
                g = [gm for gm, r, s in zip(THESIS_GAMMAS, rs, st, strict=True) if s]
                v = [r[k] for r, s in zip(rs, st, strict=True) if s]
                (ln,) = ax.plot(g, v, "o-", ms=3, lw=1, label=law)
                ug = [gm for gm, s in zip(THESIS_GAMMAS, st, strict=True) if not s]
                ax.plot(ug, [0.0] * len(ug), "x", color=ln.get_color(), ms=6)
                if bound is not None and bound > THESIS_GAMMAS[0]:
                    ax.axvline(bound, color=ln.get_color(), ls=":", lw=1)
        for i, k in enumerate(keys):
            axes[i, j].set_xscale("log")
            axes[i, j].grid(True, alpha=0.3)
            axes[i, j].set_title(f"{man} {w}: {k}", fontsize=8)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(
        f"profile {profile}: sensitivity to γ (x = unstable; dotted = stability boundary)",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def plot_fuzzy(results: Sequence[Mapping], man: str, w: str, path: Path, profile: str) -> Path:
    """Figures 28–31: E_f(t) of the four cases per speed limit, with the baseline and (at
    135 °/s) the fixed γ of Figure 28."""
    plt = _plt()
    fig, axes = plt.subplots(len(FUZZY_LIMITS), 1, figsize=(8, 11), sharex=True)
    for ax, lim in zip(axes, FUZZY_LIMITS, strict=True):
        for r in results:
            s = r["spec"]
            if s["maneuver"]["name"] != man or s["env_config"]["joint_speed_limit_deg_s"] != lim:
                continue
            if s["law"] != BASELINE and s["weighting"] != w:
                continue
            lab = s["supervisor"] + (
                f" (U@{r['metrics']['t_unstable']:.2f})" if r["metrics"]["unstable"] else ""
            )
            style = dict(color="k", ls="--") if s["law"] == BASELINE else {}
            ax.plot(r["history"]["t"], r["history"]["E_f"], lw=1, label=lab, **style)
        ax.set_title(f"{man} {w} limit {lim:g} °/s", fontsize=8)
        ax.set_yscale("symlog", linthresh=1.0)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=6, ncol=2)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"profile {profile}: fuzzy supervisor, E_f(t)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


# ------------------------------------------------------------------------------ robustness
def scan_findings(ix, mans=("T", "Y")) -> dict[str, dict[str, bool | None]]:
    """Per-pose versions of the key claims: {claim: {maneuver: holds}} (None = not checkable)."""

    def r(m, law, w, sup):
        return ix.get((m, law, w, sup))

    out: dict[str, dict] = {}
    out["F1 GPM γ=1e-5 ≈ baseline"] = {
        m: (lambda v: None if v is None else abs(v - 1) <= 0.02)(
            _energy(r(m, "gpm", "W1", "fixed_1e-5"))
        )
        for m in mans
    }
    out["F2 MM1 ≈ RW-DE (γ=0.1)"] = {}
    for m in mans:
        a, b = r(m, "mm1", "W1", "fixed_0.1"), r(m, "rw_de", "W1", "fixed_0.1")
        out["F2 MM1 ≈ RW-DE (γ=0.1)"][m] = (
            None
            if a is None or b is None
            else (a["unstable"] == b["unstable"])
            and (a["unstable"] or abs(_energy(a) - _energy(b)) <= 0.05)
        )
    out["F3 RPA-DE unstable at 1e-5"] = {
        m: (lambda x: None if x is None else bool(x["unstable"]))(
            r(m, "rpa_de", "W1", "fixed_1e-5")
        )
        for m in ("T",)
    }
    out["F4 RW-DE stable at 1e-5 on T"] = {"T": _stable(r("T", "rw_de", "W1", "fixed_1e-5"))}
    out["F5 RW-DE unstable at 1e-5 on Y"] = {
        "Y": (lambda x: None if x is None else bool(x["unstable"]))(
            r("Y", "rw_de", "W1", "fixed_1e-5")
        )
    }
    out["F6 γ=1e-2 stabilises RW-DE with E_f∫ < 1"] = {
        m: (lambda x: None if x is None else (not x["unstable"] and _energy(x) < 1.0))(
            r(m, "rw_de", "W1", "fixed_1e-2")
        )
        for m in mans
    }
    out["F7/F8 W3 more energy, lower peak (RW-DE γ=0.1)"] = {}
    for m in mans:
        a, b = r(m, "rw_de", "W1", "fixed_0.1"), r(m, "rw_de", "W3", "fixed_0.1")
        out["F7/F8 W3 more energy, lower peak (RW-DE γ=0.1)"][m] = (
            None
            if a is None or b is None or a["unstable"] or b["unstable"]
            else _energy(b) > _energy(a) and b["peak_speed"] < a["peak_speed"]
        )
    out["F9/F11 e up, CE down from γ=0.1 to 1 (RW-DE)"] = {}
    for m in mans:
        a, b = r(m, "rw_de", "W1", "fixed_0.1"), r(m, "rw_de", "W1", "fixed_1.0")
        out["F9/F11 e up, CE down from γ=0.1 to 1 (RW-DE)"][m] = (
            None
            if a is None or b is None or a["unstable"] or b["unstable"]
            else b["e_norm"] > a["e_norm"] and b["CE_norm"] < a["CE_norm"]
        )
    out["F12 CE_norm < 0.8 at γ=1"] = {
        m: (lambda v: None if v is None else v < 0.8)(
            _val(r(m, "rw_de", "W1", "fixed_1.0"), "CE_norm")
        )
        for m in mans
    }
    out["F14 fixed 1e-5 U, 1e-2 and 5e-2 stable"] = {
        m: (lambda s: None if None in s else s == [False, True, True])(
            [_stable(r(m, "rw_de", "W1", fixed_name(g))) for g in FUZZY_FIXED]
        )
        for m in mans
    }
    out["F15 fuzzy stable, between 1e-2 and 5e-2"] = {}
    out["F16 truth factor: case 1 > 2 > 3"] = {}
    out["F17 rate factor: case 4 < 3"] = {}
    for m in mans:
        fz = [r(m, "rw_de", "W1", f"fuzzy_case{c}@135") for c in FUZZY_CASES]
        e = [_energy(x) for x in fz]
        lo, hi = (
            _energy(r(m, "rw_de", "W1", "fixed_5e-2")),
            _energy(r(m, "rw_de", "W1", "fixed_1e-2")),
        )
        stable = all(_stable(x) for x in fz)
        out["F15 fuzzy stable, between 1e-2 and 5e-2"][m] = (
            False
            if not stable
            else None
            if lo is None or hi is None
            else all(min(lo, hi) <= x <= max(lo, hi) for x in e)
        )
        out["F16 truth factor: case 1 > 2 > 3"][m] = None if None in e[:3] else e[0] > e[1] > e[2]
        out["F17 rate factor: case 4 < 3"][m] = None if None in e[2:] else e[3] < e[2]
    return out


def scan_specs(profile: Profile, poses: Sequence[Mapping]) -> list[SpecSet]:
    sets = []
    for i, p in enumerate(poses):
        ss = SpecSet(profile, profile.model_config(base_nominal_deg=p["base_deg"]))
        for name in ("T", "Y"):
            man = dataclasses.replace(
                profile.maneuver(name, robot_initial_deg=p["theta0_deg"]), name=f"{name}@p{i:02d}"
            )
            for law, w, sup in SCAN_RUNS:
                ss.add(man, law, w, sup, {"joint_speed_limit_deg_s": 135.0})
        sets.append(ss)
    return sets


def _strip_pose(rows: Sequence[Mapping]) -> list[dict]:
    return [dict(r, maneuver=str(r["maneuver"]).split("@")[0]) for r in rows]


# ------------------------------------------------------------------------------ driver
def reproduce(
    out_dir: str | Path = "results/reproduce",
    profiles: Sequence[str] = DEFAULT_PROFILES,
    scan_profiles: Sequence[str] = DEFAULT_SCAN_PROFILES,
    n_poses: int = 30,
    pose_seed: int = 2026,
    jobs: int | None = None,
    progress: bool = True,
    rerun: bool = False,
    log: Callable[[str], None] = print,
) -> dict[str, Any]:
    """Run every study for ``profiles`` (robustness scan for ``scan_profiles``) and write the
    outputs under ``out_dir`` (see module doc). Returns the findings and the scan fractions."""
    t0 = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    profs = [load_profile(p) for p in profiles]
    scan_set = set(scan_profiles) & {p.name for p in profs}
    plan: dict[str, dict[str, Any]] = {}
    all_specs: OrderedDict[str, RunSpec] = OrderedDict()
    for prof in profs:
        TY = [prof.maneuver("T"), prof.maneuver("Y")]
        fixed, fuzzy = SpecSet(prof), SpecSet(prof)
        fixed_study_specs(fixed, TY)
        fuzzy_study_specs(fuzzy, TY)
        poses = scan_poses(n_poses, pose_seed, prof) if prof.name in scan_set else []
        scans = scan_specs(prof, poses)
        plan[prof.name] = {"fixed": fixed, "fuzzy": fuzzy, "poses": poses, "scans": scans}
        for ss in (fixed, fuzzy, *scans):
            all_specs.update(ss.specs)
    log(
        f"reproduce: {len(all_specs)} runs for profiles {[p.name for p in profs]} "
        f"(scan: {sorted(scan_set)}, {n_poses} poses)"
    )
    grid = run_grid(list(all_specs.values()), out, jobs=jobs, progress=progress, rerun=rerun)
    if grid.failures:
        raise RuntimeError("reproduce: failed runs:\n  " + "\n  ".join(grid.failures.values()))
    by_key = {r["key"]: r for r in grid.ok}
    findings: dict[str, dict[str, tuple[str, dict]]] = {}
    scan_tables: dict[str, dict] = {}
    for prof in profs:
        pd_ = out / prof.name
        pd_.mkdir(exist_ok=True)
        P = plan[prof.name]
        rows_fixed = _rows_for(by_key, P["fixed"].specs)
        write_csv(pd_ / "fixed_weight.csv", rows_fixed, CSV_COLUMNS)
        (pd_ / "fixed_weight.md").write_text(
            f"# Fixed-weight study (§6), profile {prof.name}\n\n{prof.description}\n\n"
            + study_tables(
                rows_fixed, metrics=("Ef_integral_norm", "e_norm", "CE_norm", "peak_speed_norm")
            )
            + "\n"
        )
        for m in ("T", "Y"):
            plot_sensitivity(rows_fixed, m, pd_ / f"sensitivity_{m}.png", prof.name)
        rows_fuzzy = _rows_for(by_key, P["fuzzy"].specs)
        write_csv(pd_ / "fuzzy.csv", rows_fuzzy, CSV_COLUMNS)
        fz_res = [by_key[k] for k in P["fuzzy"].specs if k in by_key]
        for m in ("T", "Y"):
            for w in ("W1", "W3"):
                plot_fuzzy(fz_res, m, w, pd_ / f"fuzzy_{m}_{w}.png", prof.name)
        ixf = _index(rows_fuzzy)
        pts, inside = table6_points(ixf, "Y")
        (pd_ / "fuzzy.md").write_text(_fuzzy_md(prof, rows_fuzzy, pts, inside))
        f = fixed_findings(_index(rows_fixed))
        f.update(fuzzy_findings(ixf))
        text, hv, traces = b_drop_finding(prof)
        f["F13"] = (text, hv)
        plot_traces(traces, pd_ / "fig23_24_B_and_T_des.png", f"profile {prof.name}: ‖B‖ and T_des")
        for man in ("T", "Y"):
            trs = [trace(prof, man, law, "W1", g) for g in (1e-5, 1e-2) for law in STUDY_LAWS]
            plot_traces(trs, pd_ / f"fig11_16_{man}.png", f"profile {prof.name}: {man}, W1")
        findings[prof.name] = f
        if P["poses"]:
            per_claim: dict[str, list] = {}
            for ss in P["scans"]:
                rows = _strip_pose(_rows_for(by_key, ss.specs))
                for claim, hv in scan_findings(_index(rows)).items():
                    per_claim.setdefault(claim, []).append(hv)
            scan_tables[prof.name] = per_claim
            (pd_ / "poses.json").write_text(json.dumps(P["poses"], indent=1))
    text = findings_markdown(profs, findings, scan_tables, n_poses, pose_seed, plan)
    (out / "findings.md").write_text(text)
    log(
        f"reproduce: {grid.executed} runs executed, {grid.reused} reused, "
        f"{time.perf_counter() - t0:.1f} s; report {out / 'findings.md'}"
    )
    return {"findings": findings, "scan": scan_tables, "grid": grid, "markdown": text}


def _fuzzy_md(prof: Profile, rows, pts, inside) -> str:
    head = [
        "maneuver",
        "W",
        "supervisor",
        "limit °/s",
        "stable",
        "E_f∫ norm",
        "e norm",
        "CE norm",
        "peak °/s",
    ]
    body = []
    for r in rows:
        if r["law"] == BASELINE:
            continue
        body.append(
            [
                r["maneuver"],
                r["weighting"],
                r["supervisor"].split("@")[0],
                fmt(float(r["supervisor"].split("@")[1]) if "@" in r["supervisor"] else 135.0),
                "U@" + fmt(r["t_unstable"], 3) if r["unstable"] else "yes",
                fmt(r["Ef_integral_norm"], 3),
                fmt(r["e_norm"], 3),
                fmt(r["CE_norm"], 3),
                fmt(r["peak_speed"], 3),
            ]
        )
    t6 = [
        [
            p["W"],
            fmt(p["limit"]),
            str(p["case"]),
            "U" if p["unstable"] else "",
            fmt(p["e_norm"], 3),
            fmt(p["CE_norm"], 3),
            fmt(p["peak_speed_norm"], 3),
            "yes" if p["inside"] else "",
        ]
        for p in pts
    ]
    return (
        f"# Fuzzy study (§7.3), profile {prof.name}\n\n{prof.description}\n\nRW-DE; the limit is "
        "the supervisor's x* and the env's θ̇_max (W3). Normalised by the baseline.\n\n"
        + markdown_table(head, body, [False] * 3 + [True] * 6)
        + f"\n\n## Table VI analogue (Y): {inside}/{len(pts)} points inside e 0.65–0.97, "
        "CE 1.4–3.4, peak 0.29–0.99\n\n"
        + markdown_table(
            ["W", "limit", "case", "U", "e", "CE", "peak", "inside"],
            t6,
            [False, True, True, False, True, True, True, False],
        )
        + "\n"
    )


def findings_markdown(profs, findings, scan_tables, n_poses, seed, plan) -> str:
    names = [p.name for p in profs]
    lines = [
        "# Reproduction findings (generated by `flexbase reproduce`)",
        "",
        "Profiles: " + "; ".join(f"`{p.name}`: {p.description}" for p in profs),
        "",
        "Verdict per profile (mechanical): reproduced = holds on every maneuver/case it is "
        "stated for, partly = on some, not = on none, n/a = not checkable (e.g. the "
        "compared runs are unstable). E_f∫ = time-integrated base energy normalised by the "
        "baseline; U = unstable.",
        "",
    ]
    head = [
        "id",
        "section",
        "thesis",
        *[f"{n}: our number" for n in names],
        *[f"{n}" for n in names],
    ]
    body = []
    for fid, sec, stmt in FINDINGS:
        cells = [fid, sec, stmt]
        cells += [findings[n].get(fid, ("", {}))[0] for n in names]
        cells += [_holds(findings[n].get(fid, ("", {}))[1]) for n in names]
        body.append(cells)
    lines.append(markdown_table(head, body))
    lines.append("")
    if scan_tables:
        lines += [
            f"## Robustness over {n_poses} seeded feasible poses (seed {seed})",
            "",
            "θ0 uniform in [-150°, 150°] per joint, nominal base angles in [30°, 90°] × "
            "[-130°, -70°]; feasible = T and Y complete under the baseline with "
            f"σ_min(J) ≥ {SCAN_SIGMA_MIN} m. Fraction of poses where the claim holds on "
            "every maneuver it is stated for (poses where it is not checkable, e.g. the "
            "compared runs unstable, count as not holding; their number in brackets).",
            "",
        ]
        sn = [n for n in names if n in scan_tables]
        claims = list(next(iter(scan_tables.values())))
        tried = {n: plan[n]["poses"][-1]["tried"] if plan[n]["poses"] else 0 for n in sn}
        body = []
        for c in claims:
            cells = [c]
            for n in sn:
                hv = scan_tables[n][c]
                ok = sum(all(v is True for v in d.values()) for d in hv)
                na = sum(any(v is None for v in d.values()) for d in hv)
                cells.append(f"{ok}/{len(hv)} ({na} n/a)")
            body.append(cells)
        lines.append(
            markdown_table(
                [
                    "claim",
                    *[f"{n} (feasible: {len(plan[n]['poses'])} of {tried[n]} drawn)" for n in sn],
                ],
                body,
            )
        )
        lines.append("")
    return "\n".join(lines)
