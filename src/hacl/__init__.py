"""hacl: History-Aware Curriculum Learning for fast quadruped locomotion."""

import os
import sys

if sys.platform == "linux" and not os.environ.get("DISPLAY"):
    # Headless Linux: offscreen rendering through EGL unless the user chose a backend (read at mujoco import).
    os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"
