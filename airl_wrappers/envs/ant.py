"""The ant and disabled ant of the AIRL transfer experiment (Fu et al., 2018, Sec. 7.2), as the
paper's authors built them.

``airl_wrappers/Ant-v0`` and ``airl_wrappers/DisabledAnt-v0`` follow ``CustomAntEnv`` of
justinjfu/inverse_rl (``inverse_rl/envs/ant_env.py``), which ``inverse_rl/envs/__init__.py``
registers as ``CustomAnt-v0`` and ``DisabledAnt-v0`` with ``gear=30`` (lines 23-26). They run on
Gymnasium's ``Ant-v5`` machinery: the model is Gymnasium's installed ``ant.xml`` (the same
body, joints, timestep 0.01, RK4 and ``frame_skip`` 5 as the authors' ``ant_env()``), edited by
``authors_ant_xml`` where the authors' model differs. Line numbers below are ``ant_env.py`` at
commit 9609933: ``ant_env()`` 7-89, ``angry_ant_crippled()`` 92-191, ``_step`` 211-232,
``_get_obs`` 234-239, ``reset_model`` 241-246. The 500-step horizon is ``max_path_length=500``
in ``scripts/ant_data_collect.py``, ``ant_irl.py`` and ``ant_transfer_disabled.py``.

The earlier variant of these ids (gear 150, Ant-v5's costs, no contact forces) is
``airl_wrappers/AntGymnasium-v0`` in ``ant_gymnasium.py``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from gymnasium import utils
from gymnasium.envs.mujoco.ant_v5 import AntEnv
from gymnasium.spaces import Box
from numpy.typing import NDArray

from airl_wrappers.envs.mjcf import compile_model

HORIZON = 500
# The registered gear=30 on all eight motors (lines 81-88); ant_env()'s own default is 150.
GEAR = 30.0
# angry_ant_crippled(): the crippled legs' four motors have gear=1 whatever ``gear`` is (187-190).
DISABLED_GEAR = 1.0
# The default geom friction [1.5, 0.5, 0.5] (line 21); Gymnasium's ant.xml has 1 0.5 0.5. The
# floor inherits it too, so every contact of the authors' ant has sliding friction 1.5.
FRICTION = "1.5 0.5 0.5"
# _step (216-222): ctrl_cost = .01 * sum(a**2), contact_cost = 0.5 * 1e-3 * sum(clip(cfrc_ext,
# -1, 1)**2), and flipped_rew = -1 unless state_vector()[2] >= 0.2 after the step. The torso is
# a sphere of radius 0.25, so only sinking 5 cm into the floor gets it below 0.2: an upside-down
# ant rests at z = 0.27 and is not charged. The penalty is kept as written, inert as it is.
CTRL_COST_WEIGHT = 0.01
CONTACT_COST_WEIGHT = 0.5e-3
CONTACT_FORCE_RANGE = (-1.0, 1.0)
LOW_TORSO_Z = 0.2
LOW_TORSO_PENALTY = -1.0
# reset_model (243-244): qpos + U(-0.1, 0.1), qvel + 0.1 * N(0, 1); Ant-v5 resets the same way.
RESET_NOISE_SCALE = 0.1

# Gymnasium's names for the legs ``angry_ant_crippled`` calls back_left_leg (at -x, -y) and
# back_right_leg (at +x, -y), and their joints (153-180). They are on the side the eyes face,
# which is why the paper calls them the front legs; forward (the reward's +x) is neither.
DISABLED_LEGS = ("back_leg", "right_back_leg")
DISABLED_JOINTS = ("hip_3", "ankle_3", "hip_4", "ankle_4")
# A third body for choosing settings (issue 14), never the disabled ant: one leg on the other
# (+y) side, Gymnasium's front_left_leg at (+x, +y), crippled the same way (length and gear).
VALIDATION_LEGS = ("front_left_leg",)
VALIDATION_JOINTS = ("hip_1", "ankle_1")
# A harder third body (session 32): the two legs at -x, behind the direction the reward pays
# for, Gymnasium's front_right_leg (-x, +y) and back_leg (-x, -y). It shares back_leg with the
# disabled ant but is not its mirror image (that would be the +y pair, nearly the test body).
REAR_LEGS = ("front_right_leg", "back_leg")
REAR_JOINTS = ("hip_2", "ankle_2", "hip_3", "ankle_3")
CRIPPLED: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "back": (DISABLED_LEGS, DISABLED_JOINTS),
    "front_left": (VALIDATION_LEGS, VALIDATION_JOINTS),
    "rear": (REAR_LEGS, REAR_JOINTS),
}
# angry_ant_crippled (154-155): thigh_length = 0.1 (was 0.2), ankle_length = 0.2 (was 0.4), per
# axis of the capsules' diagonal fromto; the ankle body moves to the thigh's new end (165, 177).
THIGH_LENGTH, ANKLE_LENGTH = 0.2, 0.4
DISABLED_THIGH_LENGTH, DISABLED_ANKLE_LENGTH = 0.1, 0.2
DISABLED_RGBA = "0.8 0.3 0.3 1"  # angry_ant_crippled's dark_red
# angry_ant_crippled lists its motors in this order (183-190), unlike ant_env() (hip_4, ankle_4,
# hip_1, ..., ankle_3, Gymnasium's order too), so action i moved another joint on the authors'
# disabled ant: a transferred policy or state-action reward met permuted actions. Both ants
# here keep one order, so that they compare alike, unless ``authors_motor_order=True``.
AUTHORS_DISABLED_MOTOR_ORDER = (
    *("hip_1", "ankle_1", "hip_2", "ankle_2"),
    *("hip_3", "ankle_3", "hip_4", "ankle_4"),
)
# ant_env(eyes=True) (31-42; angry_ant_crippled 120-130): two eyes, pupils and brows on the
# torso, facing -y. They add about 1% to the mass and can touch the floor: body, not decoration.
# (name, from, to, radius, rgba) for the eye at x > 0; the other is its mirror image in x.
_EYE_X, _EYE_Y, _EYE_Z = 0.07, -0.21, 0.1
_EYE_PARTS = (
    ("eye", (_EYE_X, 0, _EYE_Z), (_EYE_X, _EYE_Y, _EYE_Z), 0.03, "1 1 1 1"),
    ("pupil", (_EYE_X, 0, _EYE_Z), (_EYE_X, _EYE_Y - 0.02, _EYE_Z), 0.02, "0 0 0 1"),
    ("brow", (_EYE_X - 0.03, _EYE_Y, _EYE_Z + 0.07), (_EYE_X + 0.03, _EYE_Y, _EYE_Z + 0.1), 0.02,
     "0 0 0 1"),
)  # fmt: skip

PAPER_SETTINGS: dict[str, Any] = {
    "ctrl_cost_weight": CTRL_COST_WEIGHT,
    "contact_cost_weight": CONTACT_COST_WEIGHT,
    "contact_force_range": CONTACT_FORCE_RANGE,
    "reset_noise_scale": RESET_NOISE_SCALE,
    "healthy_reward": 0.0,  # the source has no alive bonus...
    "terminate_when_unhealthy": False,  # ...and ends an episode only at its time limit
    "include_cfrc_ext_in_observation": True,
    "exclude_current_positions_from_observation": True,
}


def _numbers(values: tuple[float, ...]) -> str:
    return " ".join(f"{v:.6g}" for v in values)


def scale_values(values: str, factor: float) -> str:
    return _numbers(tuple(float(v) * factor for v in values.split()))


def _leg(root: ET.Element, name: str) -> tuple[ET.Element, ET.Element, ET.Element]:
    leg = root.find(f".//body[@name='{name}']")
    thigh = leg.find("body") if leg is not None else None
    ankle = thigh.find("body") if thigh is not None else None
    if leg is None or thigh is None or ankle is None:
        raise ValueError(f"ant XML has no leg {name!r} with a thigh and an ankle body")
    return leg, thigh, ankle


def shorten_legs(root: ET.Element, legs: tuple[str, ...], thigh: float, ankle: float) -> None:
    """Scale the thigh capsule of each leg in ``legs`` (and the ankle body's position on it) by
    ``thigh`` and its ankle capsule by ``ankle``, keep the torso-to-hip connector, colour it red."""
    for name in legs:
        leg, thigh_body, ankle_body = _leg(root, name)
        for geom in leg.iter("geom"):
            geom.set("rgba", DISABLED_RGBA)
        for body, factor in ((thigh_body, thigh), (ankle_body, ankle)):
            capsule = body.find("geom")
            if capsule is None or "fromto" not in capsule.attrib:
                raise ValueError(f"leg {name!r}: expected a capsule given by fromto")
            capsule.set("fromto", scale_values(capsule.attrib["fromto"], factor))
        ankle_body.set("pos", scale_values(ankle_body.attrib.get("pos", "0 0 0"), thigh))


def authors_ant_xml(
    source: str,
    disabled: bool = False,
    authors_motor_order: bool = False,
    crippled: str = "back",
) -> str:
    """Edit Gymnasium's ``ant.xml`` into the authors' ``ant_env(gear=30)`` or, with ``disabled``,
    ``angry_ant_crippled(gear=30)``: gear, friction and eyes as above; on the disabled ant the
    legs of ``CRIPPLED[crippled]`` (``"back"``: ``DISABLED_LEGS``, the authors'; ``"front_left"``:
    the validation ant's; ``"rear"``: the rear validation ant's) shortened to
    ``DISABLED_*_LENGTH`` and their motors at gear 1.
    ``authors_motor_order`` also reorders the disabled ant's motors as the authors' were.
    Raises ``ValueError`` if the source does not have the expected structure."""
    if crippled not in CRIPPLED:
        raise ValueError(f"crippled must be one of {sorted(CRIPPLED)}, got {crippled!r}")
    if authors_motor_order and crippled != "back":
        raise ValueError("authors_motor_order is the authors' disabled ant's: crippled='back'")
    legs, joints = CRIPPLED[crippled]
    root = ET.fromstring(source)
    default_geom = root.find("default/geom")
    torso = root.find(".//body[@name='torso']")
    motors = {m.get("joint", ""): m for m in root.iter("motor")}
    if default_geom is None or torso is None or not set(DISABLED_JOINTS) <= set(motors):
        raise ValueError("ant XML lacks a default geom, a torso or the hip_3/4, ankle_3/4 motors")
    default_geom.set("friction", FRICTION)
    for side, sign in (("1", 1.0), ("2", -1.0)):
        for part, start, end, radius, rgba in _EYE_PARTS:
            points = (sign * start[0], *start[1:], sign * end[0], *end[1:])
            ET.SubElement(torso, "geom", name=f"{part}_{side}", type="capsule",
                          fromto=_numbers(points), size=f"{radius:g}", rgba=rgba)  # fmt: skip
    for motor in motors.values():
        motor.set("gear", f"{GEAR:g}")
    if disabled:
        thigh, ankle = DISABLED_THIGH_LENGTH / THIGH_LENGTH, DISABLED_ANKLE_LENGTH / ANKLE_LENGTH
        shorten_legs(root, legs, thigh, ankle)
        for joint in joints:
            motors[joint].set("gear", f"{DISABLED_GEAR:g}")
        if authors_motor_order:
            actuator = root.find("actuator")
            assert actuator is not None  # it holds the motors found above
            for motor in list(actuator):
                actuator.remove(motor)
            actuator.extend(motors[joint] for joint in AUTHORS_DISABLED_MOTOR_ORDER)
        root.set("model", "disabled_ant" if crippled == "back" else f"{crippled}_crippled_ant")
    return ET.tostring(root, encoding="unicode")


class AuthorsAntEnv(AntEnv):
    """The authors' ``CustomAntEnv`` (``disabled=True``: the crippled ant) on Gymnasium's Ant-v5.

    Reward per step: ``qvel[0]`` before the step (the source reads it before simulating) −
    0.01‖a‖² − 0.5·10⁻³‖clip(cfrc_ext, −1, 1)‖², and −1 while the torso's z after the step is
    not ≥ 0.2. ``info`` has each part (``reward_low_torso`` is the source's ``reward_flipped``).
    Observation: ``qpos[2:]``, ``qvel`` and the clipped ``cfrc_ext`` of all 14 bodies, the
    world body's always-zero row included as in the source: 13 + 14 + 84 = 111 numbers.
    ``authors_motor_order=True`` gives the disabled ant the authors' motor order (see
    ``AUTHORS_DISABLED_MOTOR_ORDER``). ``crippled`` picks the disabled legs (``CRIPPLED``).
    Any ``Ant-v5`` keyword overrides ``PAPER_SETTINGS``.
    """

    def __init__(
        self,
        disabled: bool = False,
        authors_motor_order: bool = False,
        crippled: str = "back",
        **kwargs: Any,
    ) -> None:
        self.disabled, self.authors_motor_order = disabled, authors_motor_order
        self.crippled = crippled
        super().__init__(**{**PAPER_SETTINGS, **kwargs})
        # AntEnv records its own positional arguments for pickling; record ours instead.
        utils.EzPickle.__init__(
            self,
            disabled=disabled,
            authors_motor_order=authors_motor_order,
            crippled=crippled,
            **kwargs,
        )
        sizes = {
            "skipped_qpos": 2 * self._exclude_current_positions_from_observation,
            "qpos": self.data.qpos.size - 2 * self._exclude_current_positions_from_observation,
            "qvel": self.data.qvel.size,
            "cfrc_ext": self.data.cfrc_ext.size * self._include_cfrc_ext_in_observation,
        }
        self.observation_structure = sizes
        n_obs = sizes["qpos"] + sizes["qvel"] + sizes["cfrc_ext"]
        self.observation_space = Box(-np.inf, np.inf, shape=(n_obs,), dtype=np.float64)

    def _initialize_simulation(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        source = Path(self.fullpath).read_text(encoding="utf-8")
        xml = authors_ant_xml(source, self.disabled, self.authors_motor_order, self.crippled)
        return compile_model(xml, self.width, self.height)

    def step(
        self, action: NDArray[np.float32]
    ) -> tuple[NDArray[np.float64], np.float64, bool, bool, dict[str, np.float64]]:
        # Read before simulating, as the source does: a step is paid the speed it starts with.
        x_velocity = np.float64(self.data.qvel[0])
        self.do_simulation(action, self.frame_skip)
        # "not >=" as in the source, so a NaN height counts as low too.
        low = not (self.data.qpos[2] >= LOW_TORSO_Z)
        parts = {
            "reward_forward": self._forward_reward_weight * x_velocity,
            "reward_ctrl": -self.control_cost(action),
            "reward_contact": -self.contact_cost,
            "reward_low_torso": LOW_TORSO_PENALTY if low else 0.0,
            "reward_survive": self.healthy_reward,
        }
        info = {"x_position": self.data.qpos[0], "y_position": self.data.qpos[1]}
        info = {k: np.float64(v) for k, v in {**info, "x_velocity": x_velocity, **parts}.items()}
        terminated = bool(self._terminate_when_unhealthy and not self.is_healthy)
        if self.render_mode == "human":
            self.render()
        return self._get_obs(), np.float64(sum(parts.values())), terminated, False, info

    def control_cost(self, action: NDArray[np.float32]) -> float:
        # In float64, as the source's actions were; a float32 sum is off in the 7th digit.
        return self._ctrl_cost_weight * float(np.sum(np.square(np.asarray(action, np.float64))))

    def _get_obs(self) -> NDArray[np.float64]:
        position = self.data.qpos.flatten()
        if self._exclude_current_positions_from_observation:
            position = position[2:]
        parts = [position, self.data.qvel.flatten()]
        if self._include_cfrc_ext_in_observation:
            parts.append(self.contact_forces.flatten())
        return np.concatenate(parts)
