"""Compiling an edited MJCF string into the model a Gymnasium ``MujocoEnv`` simulates."""

from __future__ import annotations

import mujoco


def compile_model(xml: str, width: int, height: int) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The model of ``xml`` and its data, its offscreen buffer at least ``width`` × ``height``
    (what ``MujocoEnv._initialize_simulation`` does for a file, done for a string)."""
    model = mujoco.MjModel.from_xml_string(xml)
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    return model, mujoco.MjData(model)
