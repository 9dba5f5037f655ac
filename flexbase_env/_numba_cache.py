"""Numba's on-disk cache, keyed to the kernel sources.

Numba keys a cached function on its own file only: after an edit of a *callee's* module (a law
in ``laws.py`` called by ``simulator.step``, a constant of ``params.py``) the cached caller
keeps running the old code. :func:`configure` points numba's cache at a directory named by a
hash of every kernel source — each module of this package that defines ``njit`` kernels and
every module of the package they import, recursively — so any edit of one of them gives a
fresh cache directory (the kernels recompile once) and unchanged sources reuse theirs.

The directory is ``$NUMBA_CACHE_DIR/flexbase-<hash>`` if ``NUMBA_CACHE_DIR`` is set, else
``flexbase_env/__pycache__/numba-<hash>`` (or ``~/.cache/flexbase/numba-<hash>`` when the
package directory is read-only). It must be set before the kernel modules are imported
(numba picks the cache locator when it decorates a function): ``flexbase_env/__init__.py``
calls :func:`configure` first.
"""

from __future__ import annotations

import hashlib
import os
import re
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
#: ``from .name import ...`` and ``from . import a, b as c``
_FROM_MODULE = re.compile(r"^\s*from \.(\w+)(?:\.\w+)* import", re.M)
_FROM_PACKAGE = re.compile(r"^\s*from \. import ([\w ,]+)", re.M)


def kernel_modules(package_dir: Path = PACKAGE_DIR) -> list[Path]:
    """The kernel sources: modules defining ``njit`` functions and, recursively, the package
    modules they import."""
    sources = {p.stem: p.read_text(encoding="utf-8") for p in package_dir.glob("*.py")}
    todo = [name for name, src in sources.items() if "njit" in src and name != Path(__file__).stem]
    seen: set[str] = set()
    while todo:
        name = todo.pop()
        if name in seen or name not in sources:
            continue
        seen.add(name)
        src = sources[name]
        todo += _FROM_MODULE.findall(src)
        for group in _FROM_PACKAGE.findall(src):
            todo += [part.split(" as ")[0].strip() for part in group.split(",")]
    return sorted(package_dir / f"{name}.py" for name in seen)


def source_hash(package_dir: Path = PACKAGE_DIR) -> str:
    """SHA-256 (16 hex digits) of the kernel sources' names and bytes."""
    h = hashlib.sha256()
    for p in kernel_modules(package_dir):
        h.update(p.name.encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def cache_dir(package_dir: Path = PACKAGE_DIR) -> Path:
    """The cache directory for the current kernel sources (see the module docstring)."""
    key = source_hash(package_dir)
    base = os.environ.get("NUMBA_CACHE_DIR")
    if base:
        return Path(base) / f"flexbase-{key}"
    pycache = package_dir / "__pycache__"
    if os.access(package_dir, os.W_OK) and (not pycache.exists() or os.access(pycache, os.W_OK)):
        return pycache / f"numba-{key}"
    return Path.home() / ".cache" / "flexbase" / f"numba-{key}"


def configure() -> Path:
    """Point numba's cache at :func:`cache_dir` (call before the kernel modules are imported)."""
    from numba.core import config

    path = cache_dir()
    config.CACHE_DIR = str(path)
    return path
