"""Offscreen still frames."""

import mujoco
import numpy as np

import vphri_mj
from vphri_mj.render import still_frame


def test_still_frame_renders_the_arm():
    model = vphri_mj.load_model("scene")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    image = still_frame(model, data, camera="overview", width=320, height=240)
    assert image.shape == (240, 320, 3) and image.dtype == np.uint8
    assert image.std() > 10  # not a blank or single-colour frame
    # Hiding the robot changes the picture: the frame shows the arm, not just the floor.
    model.geom_rgba[model.geom_bodyid > 0, 3] = 0.0
    empty = still_frame(model, data, camera="overview", width=320, height=240)
    assert np.mean(np.any(image != empty, axis=2)) > 0.005
