"""Training: Brax-style PPO with presets, exact resume, progress, logs and multi-device runs."""

from skaterl.train.config import PRESETS, apply_override, make_config
from skaterl.train.loop import TrainingDiverged
from skaterl.train.run import load_run_config, train

__all__ = ["PRESETS", "TrainingDiverged", "apply_override", "load_run_config", "make_config",
           "train"]
