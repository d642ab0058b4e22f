"""The earlier ant pair, ``airl_wrappers/AntGymnasium-v0`` and ``DisabledAntGymnasium-v0``.

Until the authors' ant (``ant.py``) took the ids ``airl_wrappers/Ant-v0`` and ``DisabledAnt-v0``,
those ids were this pair: the shipped ``airl_wrappers__AntGymnasium-v0.npz`` demonstrations and
the disabled-ant results in docs/results.md were made on it. It is kept so that they still fit.

Both are Gymnasium's ``Ant-v5`` with a reward of forward velocity minus control and contact
costs (no healthy bonus), no early termination, and an observation without contact forces.
``DisabledAntEnv`` compiles an edited copy of Gymnasium's installed ``ant.xml`` in which two
legs have half-length thigh and ankle capsules and 1/30 of the motor gear.

The disabled pair is the two legs on the -y side of the torso (Gymnasium names them
``back_leg`` and ``right_back_leg``; joints ``hip_3``/``ankle_3`` and ``hip_4``/``ankle_4``).
These are the legs the original code crippled: its ant had eyes on the -y side, which is why
the paper calls them the "front" legs. Forward is +x for both ants.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import mujoco
from gymnasium import utils
from gymnasium.envs.mujoco.ant_v5 import AntEnv

# The same two legs as the authors' disabled ant (ant.py), halved in the same way.
from airl_wrappers.envs.ant import DISABLED_JOINTS, DISABLED_LEGS, scale_values, shorten_legs
from airl_wrappers.envs.mjcf import compile_model

HORIZON = 500
LENGTH_SCALE = 0.5
GEAR_SCALE = 1.0 / 30.0

ANT_DEFAULTS: dict[str, Any] = {
    # No alive bonus: the true reward is forward velocity minus costs, as in the paper.
    "healthy_reward": 0.0,
    # A fixed 500-step horizon; a flipped ant simply keeps collecting (poor) reward.
    "terminate_when_unhealthy": False,
    # Contact forces depend on the body's shape and mass, which differ between the two ants,
    # and are noisy; a state-only reward learned on them would not transfer.
    "include_cfrc_ext_in_observation": False,
    # x, y are left out (Gymnasium's default) so a state-only reward cannot key on where the
    # ant is; forward velocity stays observable through qvel[0].
    "exclude_current_positions_from_observation": True,
}


def disabled_ant_xml(source: str) -> str:
    """Edit the MJCF of Gymnasium's ant: shrink and weaken the legs in ``DISABLED_LEGS``.

    For each such leg the thigh capsule and the ankle capsule are halved (their ``fromto``
    end points, and the position of the ankle body on the thigh). The short connector from
    the torso to the hip is kept. The motors of ``DISABLED_JOINTS`` get 1/30 of their gear.
    Raises ``ValueError`` if the source does not have the expected structure.
    """
    root = ET.fromstring(source)
    shorten_legs(root, DISABLED_LEGS, LENGTH_SCALE, LENGTH_SCALE)
    found: set[str] = set()
    for motor in root.iter("motor"):
        joint = motor.get("joint", "")
        if joint in DISABLED_JOINTS:
            motor.set("gear", scale_values(motor.get("gear", "1"), GEAR_SCALE))
            found.add(joint)
    if found != set(DISABLED_JOINTS):
        raise ValueError(f"ant XML lacks motors for {sorted(set(DISABLED_JOINTS) - found)}")
    root.set("model", "disabled_ant")
    return ET.tostring(root, encoding="unicode")


class AirlAntEnv(AntEnv):
    """Gymnasium's ``Ant-v5`` with the AIRL settings in ``ANT_DEFAULTS`` (overridable)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**{**ANT_DEFAULTS, **kwargs})
        # AntEnv records its own positional arguments for pickling; record ours instead so
        # that unpickling calls this constructor with what it was given.
        utils.EzPickle.__init__(self, **kwargs)


class DisabledAntEnv(AirlAntEnv):
    """Ant with two legs shrunk and nearly unpowered (see ``disabled_ant_xml``).

    ``xml_file`` (default: Gymnasium's ``ant.xml``) is the model that gets edited, so the two
    ants differ only by the edit even if Gymnasium's model changes.
    """

    def _initialize_simulation(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        xml = disabled_ant_xml(Path(self.fullpath).read_text(encoding="utf-8"))
        return compile_model(xml, self.width, self.height)
