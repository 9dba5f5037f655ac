"""The evaluation grid: supervisors × maneuvers × laws × weightings as resolved run specs.

The baseline (``law="baseline"``, u = 0, γ irrelevant: a fixed γ = 0 is applied) of every
maneuver is always part of the grid, once per maneuver (the weighting does not enter the baseline
law; ``W1`` is used), so every row can be normalised by it (see :mod:`flexbase.evaluate.report`).

Maneuvers: ``"T"``, ``"Y"``, ``"random:N"`` (N seeded random maneuvers,
:func:`flexbase_env.maneuver.random_set`), or a mapping with the fields of
:class:`flexbase_env.config.ManeuverConfig`. Supervisors: specs of
:mod:`flexbase.evaluate.supervisor_spec` (names, YAML files, trained run directories). The pieces:
:mod:`flexbase.evaluate.spec` (run specs and keys), :mod:`flexbase.evaluate.store` (JSON results),
:mod:`flexbase.evaluate.run` (one run), :mod:`flexbase.evaluate.pool` (many runs, in parallel, resumable).
"""

from __future__ import annotations

import sys
import warnings
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from flexbase_env.config import LAWS, WEIGHTINGS, ConfigError
from flexbase_env.maneuver import EVALUATION_SEED, resolve_maneuvers

from .spec import RunSpec, resolve_spec
from .supervisor_spec import BASELINE, ResolvedSupervisor, SupervisorUnavailable, resolve_supervisor


def build_grid(
    supervisors: Sequence[str],
    maneuvers: Sequence[Any],
    laws: Sequence[str] = ("rw_de",),
    weightings: Sequence[str] = ("W1",),
    env: Mapping[str, Any] | None = None,
    seed: int = EVALUATION_SEED,
    warn: Callable[[str], None] | None = None,
    progress: bool = False,
) -> tuple[list[RunSpec], dict[str, str]]:
    """Run specs of the grid, in order maneuver → (baseline, law → weighting → supervisor),
    and ``{supervisor: reason}`` of the supervisors skipped as unavailable (a PPO policy not
    trained yet; ``warn`` is called with a message, default :func:`warnings.warn`).
    ``progress``: progress bars on stderr while ``random:N`` is drawn and the specs are built
    (``random:100000`` takes about a minute)."""
    for law in laws:
        if law not in LAWS:
            raise ConfigError(f"laws: must be among {list(LAWS)}, got {law!r}")
    for w in weightings:
        if w not in WEIGHTINGS:
            raise ConfigError(f"weightings: must be among {list(WEIGHTINGS)}, got {w!r}")
    from tqdm.auto import tqdm

    n_random = sum(
        int(m.split(":", 1)[1])
        for m in maneuvers
        if isinstance(m, str) and m.startswith("random:") and m[7:].isdigit()
    )
    with tqdm(
        total=n_random,
        desc="maneuvers",
        unit="maneuver",
        file=sys.stderr,
        disable=not progress or n_random == 0,
        dynamic_ncols=True,
    ) as bar:
        done = [0]

        def tick(k: int) -> None:  # k: draws so far of the current random:N
            bar.update(k - done[0] if k >= done[0] else k)
            done[0] = k

        mans = resolve_maneuvers(maneuvers, seed, progress=tick)
    sups: list[ResolvedSupervisor] = []
    skipped: dict[str, str] = {}
    for spec in dict.fromkeys(supervisors):  # ordered, de-duplicated
        if spec == BASELINE:
            continue  # always run
        try:
            sup = resolve_supervisor(spec)
        except SupervisorUnavailable as exc:
            (warn or (lambda m: warnings.warn(m, stacklevel=3)))(
                f"skipping supervisor {spec!r}: {exc}"
            )
            skipped[spec] = str(exc)
            continue
        other = next((s for s in sups if s.name == sup.name), None)
        if other is not None:
            raise ConfigError(
                f"supervisors: two specs are both named {sup.name!r}; rename one "
                "(a run directory or YAML file is named by its last path part)"
            )
        sups.append(sup)
    law_list = [law for law in dict.fromkeys(laws) if law != BASELINE]
    specs: list[RunSpec] = []
    for m in tqdm(
        mans,
        desc="run specs",
        unit="maneuver",
        file=sys.stderr,
        dynamic_ncols=True,
        disable=not progress or len(mans) < 100,
    ):
        specs.append(resolve_spec(BASELINE, m, BASELINE, "W1", env))
        for law in law_list:
            for w in dict.fromkeys(weightings):
                for sup in sups:
                    specs.append(resolve_spec(sup, m, law, w, env))
    return specs, skipped
