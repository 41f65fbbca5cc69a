"""a2: abstract demonstrations and adaptive exploration for multi-step sparse-reward RL."""

__version__ = "0.1.0"
