"""flexbase: a kinematically redundant robot on a flexible base as an RL and control benchmark.

The repository's folders install under this one import name, so that none of them can collide
with another distribution's top-level package (Hugging Face's ``evaluate``, a project's own
``train`` ...): ``supervisors/`` is :mod:`flexbase.supervisors`, ``train/`` is
:mod:`flexbase.train`, ``evaluate/`` is :mod:`flexbase.evaluate`, ``configs/`` is
:mod:`flexbase.configs` (``[tool.setuptools.package-dir]`` in ``pyproject.toml``). The simulator
and the Gymnasium environment stay :mod:`flexbase_env` (``import flexbase_env`` registers
``FlexBase-v1``; it imports neither torch nor stable-baselines3).
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("flexbase")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"

# In a source checkout whose install predates this layout (or that is not installed at all), the
# folders sit beside this package: let ``flexbase.<folder>`` find them there too.
_ROOT = __import__("pathlib").Path(__file__).resolve().parent.parent
if (_ROOT / "pyproject.toml").is_file() and (_ROOT / "supervisors" / "__init__.py").is_file():
    __path__.append(str(_ROOT))  # noqa: F821 (a package's __path__)
