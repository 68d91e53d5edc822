import os

# Headless rendering on these machines: EGL through Mesa, unless the caller chose otherwise.
os.environ.setdefault("MUJOCO_GL", "egl")
