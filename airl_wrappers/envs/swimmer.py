"""``airl_wrappers/ValidationSwimmer-v0`` and ``ValidationSwimmerShort-v0``: Gymnasium's
Swimmer-v5 with a longer (1.5) or a shorter (0.7) tail.

Bodies for choices about swimmers that must not look at Swimmer-v5, the Table 2 env (imitation
has no held-out env of its own). Everything is Swimmer-v5's (reward, observation, 1000-step
horizon, reset noise) except the model: the last segment's capsule is ``tail_length`` long
(``TAIL_LENGTH`` by default) instead of 1, and since the model takes its masses and inertias
from its geoms, its mass changes in proportion.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import mujoco
from gymnasium import utils
from gymnasium.envs.mujoco.swimmer_v5 import SwimmerEnv

from airl_wrappers.envs.mjcf import compile_model

TAIL_LENGTH = 1.5


def longer_tail_xml(source: str, length: float = TAIL_LENGTH) -> str:
    """Gymnasium's ``swimmer.xml`` with the ``back`` body's capsule ``length`` long (it runs
    from the joint along −x). Raises ``ValueError`` if the source has no such capsule."""
    root = ET.fromstring(source)
    capsule = root.find(".//body[@name='back']/geom")
    if capsule is None or capsule.get("fromto") != "0 0 0 -1 0 0":
        raise ValueError("swimmer XML: expected a 'back' body whose capsule runs 0 0 0 -1 0 0")
    capsule.set("fromto", f"0 0 0 {-length:.6g} 0 0")
    return ET.tostring(root, encoding="unicode")


class ValidationSwimmerEnv(SwimmerEnv):
    """Swimmer-v5 with the tail segment ``tail_length`` long; any Swimmer-v5 keyword applies."""

    def __init__(self, tail_length: float = TAIL_LENGTH, **kwargs: Any) -> None:
        self.tail_length = float(tail_length)
        super().__init__(**kwargs)
        # SwimmerEnv records its own arguments for pickling; record ours as well.
        utils.EzPickle.__init__(self, tail_length=tail_length, **kwargs)

    def _initialize_simulation(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        source = Path(self.fullpath).read_text(encoding="utf-8")
        return compile_model(longer_tail_xml(source, self.tail_length), self.width, self.height)
