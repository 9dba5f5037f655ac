"""flexbase: the evaluation harness.

* :mod:`evaluate.grid` – run specs, their stable keys, one atomic JSON result per run, the
  (parallel, resumable) grid runner;
* :mod:`evaluate.report` – metrics table (CSV, Markdown), random-set aggregate, plots;
* :mod:`evaluate.study` – the fixed-weight study of the thesis' §6 (:func:`run_study`);
* :mod:`evaluate.config` – the validated evaluate YAML (``configs/evaluate/default.yaml``);
* :mod:`evaluate.cli` – ``flexbase evaluate`` / ``flexbase study`` (also ``python -m evaluate``).
"""

from .study import run_study

__all__ = ["run_study"]
