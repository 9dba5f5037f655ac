"""JSON storage of run results: one file ``<runs>/<key>.json`` per run, written atomically."""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from flexbase_env.config import write_atomic


def plain(x: Any) -> Any:
    """JSON-ready copy (tuples → lists, numpy scalars → Python, non-finite floats → None)."""
    if isinstance(x, Mapping):
        return {str(k): plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return plain(x.tolist())
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        x = float(x)
        return x if math.isfinite(x) else None
    return x


def digest(obj: Any, n: int = 20) -> str:
    """The first ``n`` hex digits of the SHA-256 of ``obj``'s canonical JSON."""
    text = json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:n]


def sha256_file(path: str | Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def write_json_atomic(path: str | Path, obj: Any) -> None:
    """Write ``obj`` as compact JSON to ``path`` atomically
    (:func:`flexbase_env.config.write_atomic`: on any error ``path`` is left untouched); after
    a power loss a damaged file fails to parse and the run is simply redone (see
    :func:`load_result`)."""
    # json.dumps (the C encoder; json.dump to a file uses the slow pure-Python one)
    write_atomic(path, json.dumps(obj, allow_nan=False, separators=(",", ":")))


def result_path(runs_dir: str | Path, key: str) -> Path:
    """Where the result of the run with ``key`` is stored."""
    return Path(runs_dir) / f"{key}.json"


def load_result(path: str | Path) -> dict[str, Any] | None:
    """A stored result, or None if the file is missing or unreadable."""
    try:
        with open(path) as fh:
            data = json.load(fh)
    except (FileNotFoundError, json.JSONDecodeError, UnicodeDecodeError):
        return None
    if not isinstance(data, dict) or "metrics" not in data or "spec" not in data:
        return None
    return data
