"""hacl: History-Aware Curriculum Learning for fast quadruped locomotion."""

__version__ = "0.1.0"
