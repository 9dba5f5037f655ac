"""flexbase: the evaluation harness.

* :mod:`flexbase.evaluate.grid` – the grid of run specs (supervisors × maneuvers × laws × weightings);
* :mod:`flexbase.evaluate.supervisor_spec` – supervisor specs (names, YAML files, run directories) and
  the files they load;
* :mod:`flexbase.evaluate.spec` – :class:`~flexbase.evaluate.spec.RunSpec`, a run resolved, and its stable key;
* :mod:`flexbase.evaluate.store` – one atomic JSON result per run;
* :mod:`flexbase.evaluate.run` – one run; :mod:`flexbase.evaluate.pool` – many runs (parallel, resumable);
* :mod:`flexbase.evaluate.goal` – the goal check of a trained policy over the grid's rows;
* :mod:`flexbase.evaluate.report` – metrics table (CSV, Markdown), random-set aggregate, plots;
* :mod:`flexbase.evaluate.study` – the fixed-weight study of the thesis' §6 (:func:`run_study`);
* :mod:`flexbase.evaluate.config` – the validated evaluate YAML (``configs/evaluate/default.yaml``);
* :mod:`flexbase.evaluate.cli` – ``flexbase evaluate`` / ``flexbase study`` (also ``python -m flexbase.evaluate``).
"""

from .study import run_study

__all__ = ["run_study"]
