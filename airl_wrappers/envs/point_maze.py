"""Shifting point-mass maze from the AIRL paper (Fu et al., 2018, Sec. 7.2, Fig. 3).

A point mass starts below a horizontal barrier and must reach a goal above it. The barrier
leaves a gap at one end; the gap switches sides between the training and the test maze, so
a policy (or a shaped reward) that memorised the training route is blocked at test time.

The frame is the usual top-down one: x grows to the right, y grows upwards. In training the
barrier spans x in [0.2, 0.6] and the way round is on the left; in test it spans x in
[-0.1, 0.4] and the way round is on the right, as in the paper's Fig. 3 caption.

Two validation mazes are not in the paper; benchmarks choose their settings on them, so that
the test maze only ever scores the final choice. In "validation" the barrier spans x in
[0.1, 0.45] and leaves a gap at both ends, the right-hand way round being the shorter. In
"validation-middle" it spans [-0.1, 0.35] and [0.5, 0.6]: the training route round the left
end is closed, and the one way through is a gap right of the goal, x in [0.35, 0.5], where
the expert never goes.
"""

from __future__ import annotations

import os
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces, utils
from gymnasium.envs.mujoco.mujoco_env import DEFAULT_SIZE, MujocoEnv
from numpy.typing import NDArray

from airl_wrappers.envs.mjcf import compile_model

ARENA_MIN = -0.1
ARENA_MAX = 0.6
START = (0.3, 0.0)
GOAL = (0.3, 0.5)
BARRIER_Y = 0.3
# x-spans of the barrier's segments: train and test from the original code (rllab-era
# inverse_rl); the validation mazes are ours (see the module docstring).
BARRIER_SPANS: dict[str, tuple[tuple[float, float], ...]] = {
    "train": ((0.2, 0.6),),
    "test": ((-0.1, 0.4),),
    "validation": ((0.1, 0.45),),
    "validation-middle": ((-0.1, 0.35), (0.5, 0.6)),
}
WALL_HALF_THICKNESS = 0.02
WALL_HALF_HEIGHT = 0.05
PARTICLE_RADIUS = 0.03
TIMESTEP = 0.01
FRAME_SKIP = 5
DAMPING = 1.0
HORIZON = 100

DEFAULT_CAMERA_CONFIG: dict[str, Any] = {
    "trackbodyid": -1,
    "distance": 1.05,
    "lookat": np.array([0.25, 0.25, 0.0]),
    "elevation": -90.0,
    "azimuth": 90.0,
}


def _box(name: str, center: tuple[float, float], half: tuple[float, float], rgba: str) -> str:
    return (
        f'<geom name="{name}" type="box" pos="{center[0]:.6g} {center[1]:.6g} 0" '
        f'size="{half[0]:.6g} {half[1]:.6g} {WALL_HALF_HEIGHT}" rgba="{rgba}" '
        'contype="0" conaffinity="1"/>'
    )


def maze_xml(variant: str) -> str:
    """MJCF of the maze with the barrier of ``variant`` (a key of `BARRIER_SPANS`)."""
    if variant not in BARRIER_SPANS:
        raise ValueError(f"variant must be one of {sorted(BARRIER_SPANS)}, got {variant!r}")
    lo, hi, t = ARENA_MIN, ARENA_MAX, WALL_HALF_THICKNESS
    mid, half = (lo + hi) / 2, (hi - lo) / 2 + t  # outer walls overlap at the corners
    wall = "0.9 0.4 0.6 1"
    walls = [
        _box("wall_south", (mid, lo), (half, t), wall),
        _box("wall_north", (mid, hi), (half, t), wall),
        _box("wall_west", (lo, mid), (t, half), wall),
        _box("wall_east", (hi, mid), (t, half), wall),
    ]
    for i, (b_lo, b_hi) in enumerate(BARRIER_SPANS[variant]):
        name = "barrier" if i == 0 else f"barrier_{i}"
        walls.append(_box(name, ((b_lo + b_hi) / 2, BARRIER_Y), ((b_hi - b_lo) / 2, t), wall))
    # condim=1 makes the walls frictionless, so the mass slides along them instead of sticking.
    # Only the particle has contype=1 and only world geoms have conaffinity=1: the particle
    # touches the walls, nothing else collides.
    return f"""
<mujoco model="point_maze_{variant}">
  <compiler angle="radian" inertiafromgeom="true"/>
  <option timestep="{TIMESTEP}" gravity="0 0 0" integrator="Euler"/>
  <default>
    <joint damping="{DAMPING}" limited="false"/>
    <geom density="1000" margin="0.002" condim="1" friction="0.5 0.1 0.1"/>
  </default>
  <visual>
    <global offwidth="{DEFAULT_SIZE}" offheight="{DEFAULT_SIZE}"/>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.3 0.3 0.3" specular="0 0 0"/>
  </visual>
  <worldbody>
    <light directional="true" pos="0.25 0.25 2" dir="0 0 -1"/>
    <geom name="floor" type="plane" pos="{mid} {mid} -{WALL_HALF_HEIGHT}"
          size="{half} {half} 0.01" rgba="0.9 0.9 0.9 1" contype="0" conaffinity="0"/>
    {"".join(walls)}
    <body name="particle" pos="{START[0]} {START[1]} 0">
      <joint name="ball_x" type="slide" axis="1 0 0"/>
      <joint name="ball_y" type="slide" axis="0 1 0"/>
      <geom name="particle_geom" type="sphere" size="{PARTICLE_RADIUS}" rgba="0 0 1 1"
            contype="1" conaffinity="0"/>
    </body>
    <site name="goal" pos="{GOAL[0]} {GOAL[1]} 0" size="0.02" rgba="0 0.9 0.1 1"/>
  </worldbody>
  <actuator>
    <motor name="force_x" joint="ball_x" ctrlrange="-1 1" ctrllimited="true"/>
    <motor name="force_y" joint="ball_y" ctrlrange="-1 1" ctrllimited="true"/>
  </actuator>
</mujoco>
"""


class PointMazeEnv(MujocoEnv, utils.EzPickle):
    """2-D point mass that must go round a barrier to reach a goal.

    Observation: world (x, y) of the mass, plus its (vx, vy) when ``include_velocity``.
    Action: force on x and y in [-1, 1]. Reward: ``-||p - goal|| - ctrl_cost_weight * ||a||^2``
    with ``p`` the position reached after the action. Never terminates; the 100-step horizon
    comes from the ``TimeLimit`` added at registration.
    """

    metadata = {
        "render_modes": ["human", "rgb_array", "depth_array", "rgbd_tuple"],
        "render_fps": int(round(1.0 / (TIMESTEP * FRAME_SKIP))),
    }

    def __init__(
        self,
        variant: str = "train",
        include_velocity: bool = False,
        ctrl_cost_weight: float = 1e-3,
        reset_noise_scale: float = 0.01,
        render_mode: str | None = None,
        width: int = DEFAULT_SIZE,
        height: int = DEFAULT_SIZE,
        **kwargs: Any,
    ) -> None:
        utils.EzPickle.__init__(
            self,
            variant=variant,
            include_velocity=include_velocity,
            ctrl_cost_weight=ctrl_cost_weight,
            reset_noise_scale=reset_noise_scale,
            render_mode=render_mode,
            width=width,
            height=height,
            **kwargs,
        )
        self._xml = maze_xml(variant)  # validates variant before MuJoCo is touched
        self.variant = variant
        self.include_velocity = include_velocity
        self._ctrl_cost_weight = ctrl_cost_weight
        self._reset_noise_scale = reset_noise_scale
        self.goal = np.array(GOAL, dtype=np.float64)
        # The walls keep the mass strictly inside the arena; speed has no hard bound.
        low = [ARENA_MIN, ARENA_MIN] + [-np.inf, -np.inf] * include_velocity
        high = [ARENA_MAX, ARENA_MAX] + [np.inf, np.inf] * include_velocity
        observation_space = spaces.Box(np.array(low), np.array(high), dtype=np.float64)
        kwargs.setdefault("default_camera_config", DEFAULT_CAMERA_CONFIG)
        # MujocoEnv insists on an existing file; the model itself is compiled from
        # self._xml in _initialize_simulation, so this module stands in for the path.
        MujocoEnv.__init__(
            self,
            os.path.abspath(__file__),
            FRAME_SKIP,
            observation_space=observation_space,
            render_mode=render_mode,
            width=width,
            height=height,
            **kwargs,
        )
        self._start = self.model.body("particle").pos[:2].copy()

    def _initialize_simulation(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        return compile_model(self._xml, self.width, self.height)

    def position(self) -> NDArray[np.float64]:
        """World (x, y) of the mass, from qpos (``xpos`` lags one substep after ``mj_step``)."""
        return np.asarray(self._start + self.data.qpos[:2], dtype=np.float64)

    def _get_obs(self) -> NDArray[np.float64]:
        if self.include_velocity:
            return np.concatenate([self.position(), self.data.qvel[:2]])
        return self.position()

    def _distance(self) -> float:
        return float(np.linalg.norm(self.position() - self.goal))

    def step(
        self, action: NDArray[np.float32]
    ) -> tuple[NDArray[np.float64], np.float64, bool, bool, dict[str, np.float64]]:
        """Apply the force for ``frame_skip`` substeps and score the position reached."""
        action = np.asarray(action, dtype=np.float64)
        self.do_simulation(action, self.frame_skip)
        distance = np.float64(self._distance())
        # Charged on the action as given, like Gymnasium's MuJoCo envs (MuJoCo clips ctrl).
        ctrl_cost = np.float64(self._ctrl_cost_weight * np.sum(np.square(action)))
        reward = -distance - ctrl_cost
        info = {"distance": distance, "reward_dist": -distance, "reward_ctrl": -ctrl_cost}
        if self.render_mode == "human":
            self.render()
        return self._get_obs(), reward, False, False, info

    def reset_model(self) -> NDArray[np.float64]:
        """Start near ``START`` at rest, up to ``reset_noise_scale`` off in position and speed."""
        s = self._reset_noise_scale
        qpos = self.init_qpos + self.np_random.uniform(-s, s, size=self.model.nq)
        qvel = self.init_qvel + self.np_random.uniform(-s, s, size=self.model.nv)
        self.set_state(qpos, qvel)
        return self._get_obs()

    def _get_reset_info(self) -> dict[str, Any]:
        return {"distance": self._distance()}
