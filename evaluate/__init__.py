"""flexbase: the evaluation harness.

* :mod:`evaluate.grid` – the grid of run specs (supervisors × maneuvers × laws × weightings);
* :mod:`evaluate.supervisor_spec` – supervisor specs (names, YAML files, run directories) and
  the files they load;
* :mod:`evaluate.spec` – :class:`~evaluate.spec.RunSpec`, a run resolved, and its stable key;
* :mod:`evaluate.store` – one atomic JSON result per run;
* :mod:`evaluate.run` – one run; :mod:`evaluate.pool` – many runs (parallel, resumable);
* :mod:`evaluate.goal` – the goal check of a trained policy over the grid's rows;
* :mod:`evaluate.report` – metrics table (CSV, Markdown), random-set aggregate, plots;
* :mod:`evaluate.study` – the fixed-weight study of the thesis' §6 (:func:`run_study`);
* :mod:`evaluate.config` – the validated evaluate YAML (``configs/evaluate/default.yaml``);
* :mod:`evaluate.cli` – ``flexbase evaluate`` / ``flexbase study`` (also ``python -m evaluate``).
"""

from .study import run_study

__all__ = ["run_study"]
