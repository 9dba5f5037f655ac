"""flexbase's YAML configuration files (model, maneuvers, env, supervisors, training, evaluation)."""

from pathlib import Path

CONFIG_DIR = Path(__file__).resolve().parent
