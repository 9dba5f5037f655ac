"""``python -m flexbase.configs``: rewrite the YAML files generated from the config dataclasses' defaults
(``configs/env/default.yaml``, ``configs/maneuvers/random.yaml``, ``configs/evaluate/default.yaml``)."""

from flexbase_env.config import write_generated_defaults

for path in write_generated_defaults():
    print(f"wrote {path}")
