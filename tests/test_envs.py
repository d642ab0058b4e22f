"""Tests for the AIRL transfer environments (shifting maze, ant and disabled ant)."""

from __future__ import annotations

import pickle
import subprocess
import sys
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

mujoco = pytest.importorskip("mujoco")

import airl_wrappers.envs as airl_envs  # noqa: E402
from airl_wrappers.envs import ant, ant_gymnasium, point_maze, swimmer  # noqa: E402

MAZE_TRAIN = "airl_wrappers/PointMazeTrain-v0"
MAZE_TEST = "airl_wrappers/PointMazeTest-v0"
ANT = "airl_wrappers/Ant-v0"
DISABLED_ANT = "airl_wrappers/DisabledAnt-v0"
GYM_ANT = "airl_wrappers/AntGymnasium-v0"
GYM_DISABLED_ANT = "airl_wrappers/DisabledAntGymnasium-v0"
MAZE_VALIDATION = "airl_wrappers/PointMazeValidation-v0"
MAZE_MIDDLE = "airl_wrappers/PointMazeValidationMiddle-v0"
VALIDATION_ANT = "airl_wrappers/ValidationAnt-v0"
REAR_ANT = "airl_wrappers/ValidationAntRear-v0"
TERMINATING_ANT = "airl_wrappers/TerminatingAnt-v0"
VALIDATION_SWIMMER = "airl_wrappers/ValidationSwimmer-v0"
SHORT_SWIMMER = "airl_wrappers/ValidationSwimmerShort-v0"
ANTS = (ANT, DISABLED_ANT, VALIDATION_ANT, REAR_ANT, GYM_ANT, GYM_DISABLED_ANT)
ALL_IDS = (
    MAZE_TRAIN,
    MAZE_TEST,
    MAZE_VALIDATION,
    MAZE_MIDDLE,
    *ANTS,
    TERMINATING_ANT,
    VALIDATION_SWIMMER,
    SHORT_SWIMMER,
)

# Waypoints through the gap at the left end (x ~ 0.05) or the right end (x ~ 0.5, or 0.56 at
# the far right) of the barrier at y = 0.3, or right of the goal (x ~ 0.425), then to the
# goal; "straight" heads for the goal directly.
ROUTES: dict[str, list[tuple[float, float]]] = {
    "left": [(0.05, 0.15), (0.05, 0.42), point_maze.GOAL],
    "right": [(0.5, 0.15), (0.5, 0.42), point_maze.GOAL],
    "middle": [(0.425, 0.15), (0.425, 0.42), point_maze.GOAL],
    "far_right": [(0.56, 0.15), (0.56, 0.42), point_maze.GOAL],
    "straight": [point_maze.GOAL],
}


def rollout(env: gym.Env[Any, Any], seed: int, actions: Sequence[np.ndarray]) -> list[Any]:
    obs, _ = env.reset(seed=seed)
    out: list[Any] = [obs]
    for action in actions:
        obs, reward, terminated, truncated, _ = env.step(action)
        out.extend([obs, reward, terminated, truncated])
    return out


def drive(env_id: str, route: str, seed: int = 0) -> tuple[float, float]:
    """Follow ``route`` with a P-controller on position; return final distance and return."""
    env = gym.make(env_id)
    pos, _ = env.reset(seed=seed)
    waypoints = list(ROUTES[route])
    total, done, info = 0.0, False, dict[str, Any]()
    while not done:
        if len(waypoints) > 1 and np.linalg.norm(pos - waypoints[0]) < 0.05:
            waypoints.pop(0)
        action = np.clip(10.0 * (np.asarray(waypoints[0]) - pos), -1.0, 1.0).astype(np.float32)
        pos, reward, terminated, truncated, info = env.step(action)
        total += float(reward)
        done = terminated or truncated
    env.close()
    return float(info["distance"]), total


def test_ids_registered_and_reimport_is_harmless() -> None:
    airl_envs.register_envs()
    for env_id in ALL_IDS:
        assert env_id in gym.registry
    assert set(airl_envs.ENV_IDS) == set(ALL_IDS)


def test_registration_module_imports_no_heavy_dependencies() -> None:
    # Load the registration file on its own: the parent package's imports are not its own.
    code = (
        "import importlib.util, sys\n"
        f"spec = importlib.util.spec_from_file_location('probe', {airl_envs.__file__!r})\n"
        "spec.loader.exec_module(importlib.util.module_from_spec(spec))\n"
        "import gymnasium\n"
        "assert 'airl_wrappers/Ant-v0' in gymnasium.registry\n"
        "print(sorted(m for m in ('torch', 'stable_baselines3', 'mujoco') if m in sys.modules))"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60
    )
    assert result.stdout.strip() == "[]"


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_passes_gymnasium_env_checker(env_id: str) -> None:
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_deterministic_under_seed(env_id: str) -> None:
    env_a, env_b = gym.make(env_id), gym.make(env_id)
    env_a.action_space.seed(3)
    actions = [env_a.action_space.sample() for _ in range(30)]
    first = rollout(env_a, 7, actions)
    again = rollout(env_a, 7, actions)  # same instance, reseeded
    other = rollout(env_b, 7, actions)  # fresh instance
    for x, y, z in zip(first, again, other, strict=True):
        np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(x, z)
    # The reset noise does depend on the seed.
    assert not np.array_equal(env_a.reset(seed=8)[0], first[0])


@pytest.mark.parametrize(
    "pair", [(MAZE_TRAIN, MAZE_TEST), (ANT, DISABLED_ANT), (GYM_ANT, GYM_DISABLED_ANT)]
)
def test_train_and_test_share_spaces(pair: tuple[str, str]) -> None:
    train, test = (gym.make(env_id) for env_id in pair)
    assert train.observation_space == test.observation_space
    assert train.action_space == test.action_space


def test_maze_spaces_and_velocity_option() -> None:
    env = gym.make(MAZE_TRAIN)
    assert env.observation_space.shape == (2,)
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
    obs, _ = env.reset(seed=0)
    np.testing.assert_allclose(obs, point_maze.START, atol=0.011)  # small reset noise
    env_v = gym.make(MAZE_TRAIN, include_velocity=True)
    obs_v, _ = env_v.reset(seed=0)
    assert obs_v.shape == (4,)
    np.testing.assert_array_equal(obs_v[:2], obs)
    np.testing.assert_array_equal(obs_v[2:], env_v.unwrapped.data.qvel)  # type: ignore[attr-defined]


def test_maze_geometry_matches_documented_numbers() -> None:
    spans = {
        MAZE_TRAIN: [(0.2, 0.6)],
        MAZE_TEST: [(-0.1, 0.4)],
        MAZE_VALIDATION: [(0.1, 0.45)],
        MAZE_MIDDLE: [(-0.1, 0.35), (0.5, 0.6)],
    }
    for env_id, segments in spans.items():
        env = gym.make(env_id)
        model = env.unwrapped.model  # type: ignore[attr-defined]
        for i, span in enumerate(segments):
            barrier = model.geom("barrier" if i == 0 else f"barrier_{i}")
            lo = barrier.pos[0] - barrier.size[0]
            hi = barrier.pos[0] + barrier.size[0]
            np.testing.assert_allclose([lo, hi, barrier.pos[1]], [*span, 0.3])
        np.testing.assert_allclose(model.geom("wall_west").pos[0], -0.1)
        np.testing.assert_allclose(model.geom("wall_east").pos[0], 0.6)
        np.testing.assert_allclose(model.geom("wall_south").pos[1], -0.1)
        np.testing.assert_allclose(model.geom("wall_north").pos[1], 0.6)
        np.testing.assert_allclose(model.body("particle").pos[:2], (0.3, 0.0))
        np.testing.assert_allclose(model.site("goal").pos[:2], (0.3, 0.5))
        np.testing.assert_allclose(model.geom("particle_geom").size[0], 0.03)
        np.testing.assert_allclose(model.opt.timestep, 0.01)
        np.testing.assert_allclose(model.dof_damping, [1.0, 1.0])
        np.testing.assert_allclose(model.opt.gravity, 0.0)
        assert env.unwrapped.frame_skip == 5  # type: ignore[attr-defined]


def test_barrier_sits_on_opposite_sides() -> None:
    results = {
        (env_id, route): drive(env_id, route)
        for env_id in (MAZE_TRAIN, MAZE_TEST, MAZE_VALIDATION, MAZE_MIDDLE)
        for route in ROUTES
    }
    # Training maze: open on the left, blocked on the right; test maze: the reverse.
    assert results[MAZE_TRAIN, "left"][0] < 0.05
    assert results[MAZE_TRAIN, "right"][0] > 0.2
    assert results[MAZE_TEST, "right"][0] < 0.05
    assert results[MAZE_TEST, "left"][0] > 0.2
    # Validation maze: open at both ends, the right-hand way round the shorter.
    assert results[MAZE_VALIDATION, "left"][0] < 0.05
    assert results[MAZE_VALIDATION, "right"][0] < 0.05
    assert results[MAZE_VALIDATION, "right"][1] > results[MAZE_VALIDATION, "left"][1]
    # Middle validation maze: the training route (left) and the test route (right) are both
    # closed; only the gap right of the goal, which no route of the expert uses, is open.
    assert results[MAZE_MIDDLE, "middle"][0] < 0.05
    assert results[MAZE_MIDDLE, "left"][0] > 0.2 and results[MAZE_MIDDLE, "far_right"][0] > 0.2
    assert results[MAZE_TEST, "far_right"][0] < 0.05  # the test maze's way round stays open
    # The direct line to the goal crosses the barrier in every maze.
    for env_id in (MAZE_TRAIN, MAZE_TEST, MAZE_VALIDATION, MAZE_MIDDLE):
        assert results[env_id, "straight"][0] > 0.2
    # Solving beats being stuck by a wide margin in the score of Table 1 (mean return).
    assert results[MAZE_TRAIN, "left"][1] > results[MAZE_TRAIN, "right"][1] + 15
    assert results[MAZE_TEST, "right"][1] > results[MAZE_TEST, "left"][1] + 15


def test_maze_reward_is_negative_distance_minus_control_cost() -> None:
    env = gym.make(MAZE_TEST)
    env.reset(seed=1)
    rng = np.random.default_rng(0)
    goal = np.array([0.3, 0.5])
    for _ in range(20):
        action = rng.uniform(-1, 1, size=2).astype(np.float32)
        obs, reward, _, _, info = env.step(action)
        distance = np.linalg.norm(obs - goal)
        expected = -distance - 0.001 * np.sum(np.square(action.astype(np.float64)))
        assert reward == pytest.approx(expected, rel=1e-12, abs=1e-12)
        assert info["distance"] == pytest.approx(distance, rel=1e-12)


@pytest.mark.parametrize(
    ("env_id", "horizon"),
    [
        (MAZE_TRAIN, 100),
        (MAZE_TEST, 100),
        (MAZE_VALIDATION, 100),
        (MAZE_MIDDLE, 100),
        *((env_id, 500) for env_id in ANTS),
        (VALIDATION_SWIMMER, 1000),
        (SHORT_SWIMMER, 1000),
    ],
)
def test_fixed_horizon_without_termination(env_id: str, horizon: int) -> None:
    env = gym.make(env_id)
    env.reset(seed=0)
    env.action_space.seed(0)
    for t in range(1, horizon + 1):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        assert not terminated
        assert truncated == (t == horizon)


# --- the authors' ant (Ant-v0, DisabledAnt-v0): inverse_rl/envs/ant_env.py, gear=30 -----------

JOINTS = ("hip_4", "ankle_4", "hip_1", "ankle_1", "hip_2", "ankle_2", "hip_3", "ankle_3")
CRIPPLED = {"hip_3", "ankle_3", "hip_4", "ankle_4"}
ZERO_ACTION = np.zeros(8, dtype=np.float32)


def motor_joints(model: Any) -> list[str]:
    return [model.joint(model.actuator_trnid[i, 0]).name for i in range(model.nu)]


def motor_gears(model: Any) -> dict[str, float]:
    return dict(zip(motor_joints(model), model.actuator_gear[:, 0].tolist(), strict=True))


def standing(env_id: str) -> tuple[gym.Env[Any, Any], Any]:
    """The ant after 40 steps of zero action: on its feet, which press on the floor."""
    env = gym.make(env_id)
    env.reset(seed=0)
    for _ in range(40):
        env.step(ZERO_ACTION)
    return env, env.unwrapped


def test_authors_ant_gear_is_30_and_1_on_the_four_crippled_motors() -> None:
    healthy, disabled = (gym.make(i).unwrapped.model for i in (ANT, DISABLED_ANT))  # type: ignore[attr-defined]
    assert motor_gears(healthy) == dict.fromkeys(JOINTS, 30.0)
    assert motor_gears(disabled) == {j: 1.0 if j in CRIPPLED else 30.0 for j in JOINTS}
    # Action i drives the same joint on both ants...
    assert motor_joints(healthy) == motor_joints(disabled) == list(JOINTS)
    np.testing.assert_array_equal(disabled.actuator_ctrlrange, [[-1.0, 1.0]] * 8)
    # ...unless asked for the order of the authors' angry_ant_crippled.
    authors: Any = gym.make(DISABLED_ANT, authors_motor_order=True).unwrapped
    order = ["hip_1", "ankle_1", "hip_2", "ankle_2", "hip_3", "ankle_3", "hip_4", "ankle_4"]
    assert motor_joints(authors.model) == order
    assert motor_gears(authors.model) == motor_gears(disabled)
    assert motor_joints(gym.make(ANT, authors_motor_order=True).unwrapped.model) == list(JOINTS)  # type: ignore[attr-defined]


@pytest.mark.parametrize("env_id", [ANT, DISABLED_ANT])
def test_authors_ant_reward_is_velocity_before_the_step_minus_costs(env_id: str) -> None:
    env, base = standing(env_id)
    qvel = base.data.qvel.copy()
    qvel[0] = 0.7
    base.set_state(base.data.qpos.copy(), qvel)
    action = np.array([0.3, -0.2, 0.1, -0.4, 0.25, 0.0, -0.15, 0.3], dtype=np.float32)
    _, reward, terminated, _, info = env.step(action)
    forces = base.data.cfrc_ext  # after the step, as the source reads them
    assert np.abs(forces).max() > 1.0  # so the clip to [-1, 1] matters
    contact = 0.5e-3 * np.sum(np.square(np.clip(forces, -1.0, 1.0)))
    ctrl = 0.01 * np.sum(np.square(action.astype(np.float64)))
    assert contact > 1e-4 and base.data.qpos[2] >= 0.2  # contact cost, no low-torso penalty
    assert abs(base.data.qvel[0] - 0.7) > 1e-3  # the speed after the step is not the one paid
    assert reward == pytest.approx(0.7 - ctrl - contact, rel=1e-12, abs=1e-12)
    expected = {"reward_forward": 0.7, "reward_ctrl": -ctrl, "reward_contact": -contact}
    assert {k: info[k] for k in expected} == pytest.approx(expected, rel=1e-12, abs=1e-15)
    assert info["reward_low_torso"] == 0.0 and info["reward_survive"] == 0.0
    assert not terminated


@pytest.mark.parametrize("env_id", [ANT, DISABLED_ANT])
def test_authors_ant_pays_minus_one_per_step_while_the_torso_is_below_0_2(env_id: str) -> None:
    env = gym.make(env_id)
    env.reset(seed=0)
    base: Any = env.unwrapped
    # No contacts: nothing holds the torso up or pushes on it, so the reward is the penalty alone.
    base.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    # (height, vertical speed) before the step; the source tests the height after it.
    for z, vz, penalty in [(0.15, 0, -1.0), (0.21, -1.0, -1.0), (0.15, 2.0, 0.0), (1.0, 0, 0.0)]:
        qpos, qvel = base.init_qpos.copy(), np.zeros(base.model.nv)
        qpos[2], qvel[2] = z, vz
        base.set_state(qpos, qvel)
        _, reward, terminated, truncated, info = env.step(ZERO_ACTION)
        assert (base.data.qpos[2] < 0.2) == (penalty < 0)
        assert info["reward_low_torso"] == penalty
        assert reward == pytest.approx(penalty, abs=1e-12)
        assert not terminated and not truncated


@pytest.mark.parametrize("env_id", [ANT, DISABLED_ANT])
def test_authors_ant_observes_qpos_without_xy_qvel_and_clipped_contact_forces(env_id: str) -> None:
    env = gym.make(env_id)
    data = env.unwrapped.data  # type: ignore[attr-defined]

    def check(obs: np.ndarray) -> None:
        assert obs.shape == env.observation_space.shape == (13 + 14 + 14 * 6,)
        np.testing.assert_array_equal(obs[:13], data.qpos[2:])
        np.testing.assert_array_equal(obs[13:27], data.qvel)
        np.testing.assert_array_equal(obs[27:], np.clip(data.cfrc_ext, -1.0, 1.0).ravel())
        np.testing.assert_array_equal(obs[27:33], 0.0)  # the world body's row, as in the source

    obs, _ = env.reset(seed=1)
    check(obs)
    env.action_space.seed(1)
    clipped = 0
    for _ in range(40):
        obs, *_ = env.step(env.action_space.sample())
        check(obs)
        clipped += np.abs(data.cfrc_ext).max() > 1.0 and np.abs(obs[33:]).max() == 1.0
    assert clipped > 5
    structure = env.unwrapped.observation_structure  # type: ignore[attr-defined]
    assert structure == {"skipped_qpos": 2, "qpos": 13, "qvel": 14, "cfrc_ext": 84}


@pytest.mark.parametrize("env_id", [ANT, DISABLED_ANT])
def test_authors_ant_reset_noise_is_uniform_0_1_on_qpos_and_normal_0_1_on_qvel(env_id: str) -> None:
    env = gym.make(env_id)
    base: Any = env.unwrapped
    start = np.zeros(15)
    start[2], start[3] = 0.75, 1.0  # torso at z = 0.75, upright, every joint at 0
    np.testing.assert_array_equal(base.init_qpos, start)
    np.testing.assert_array_equal(base.init_qvel, np.zeros(14))
    dq, dv = [], []
    for seed in range(400):
        env.reset(seed=seed)
        dq.append(base.data.qpos - start)
        dv.append(base.data.qvel.copy())
    qpos_noise, qvel_noise = np.abs(dq), np.array(dv)
    assert qpos_noise.max() <= 0.1 and qpos_noise.max(axis=0).min() > 0.09  # every coordinate
    assert qpos_noise.mean() == pytest.approx(0.05, abs=0.003)  # uniform: E|U(-0.1, 0.1)| = 0.05
    assert qvel_noise.std() == pytest.approx(0.1, abs=0.005) and np.abs(qvel_noise).max() > 0.25


def leg_geometry(model: Any, hip: str) -> tuple[float, float, float, float]:
    """Thigh and ankle capsule lengths per axis (they run along a diagonal of the x-y plane), the
    ankle's offset on the thigh per axis, and the ankle capsule's radius."""
    thigh_body = model.joint(hip).bodyid[0]
    ankle_body = int(np.flatnonzero(model.body_parentid == thigh_body)[0])
    thigh, ankle = (
        int(np.flatnonzero(model.geom_bodyid == b)[0]) for b in (thigh_body, ankle_body)
    )
    offset = np.abs(model.body_pos[ankle_body][:2])
    assert offset[0] == pytest.approx(offset[1])
    per_axis = 2 / np.sqrt(2)  # geom_size[1] is half the capsule's length
    lengths = model.geom_size[[thigh, ankle], 1] * per_axis
    return float(lengths[0]), float(lengths[1]), float(offset[0]), float(model.geom_size[ankle, 0])


def test_authors_disabled_ant_has_half_length_back_legs() -> None:
    healthy, disabled = (gym.make(i).unwrapped.model for i in (ANT, DISABLED_ANT))  # type: ignore[attr-defined]
    full, short = (0.2, 0.4, 0.2, 0.08), (0.1, 0.2, 0.1, 0.08)
    for hip in ("hip_1", "hip_2", "hip_3", "hip_4"):
        assert leg_geometry(healthy, hip) == pytest.approx(full)
        assert leg_geometry(disabled, hip) == pytest.approx(short if hip in CRIPPLED else full)
    # The source's back_left_leg (-x, -y) and back_right_leg (+x, -y): the side the eyes face.
    for hip, x_side in (("hip_3", -1.0), ("hip_4", 1.0)):
        hip_pos = disabled.body_pos[disabled.joint(hip).bodyid[0]]
        np.testing.assert_allclose(hip_pos, [0.2 * x_side, -0.2, 0.0])
    assert disabled.body_subtreemass[1] < healthy.body_subtreemass[1]


@pytest.mark.parametrize("env_id", [ANT, DISABLED_ANT])
def test_authors_ant_friction_eyes_and_physics(env_id: str) -> None:
    base: Any = gym.make(env_id).unwrapped
    model = base.model
    np.testing.assert_array_equal(model.geom_friction[:, 0], 1.5)  # the floor's too
    torso = model.body("torso").id
    for side in "12":
        for part in ("eye", "pupil", "brow"):
            geom = model.geom(f"{part}_{side}")
            assert geom.bodyid[0] == torso and geom.pos[1] < -0.09  # on the -y side
    assert model.opt.timestep == 0.01 and model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert base.frame_skip == 5
    assert model.nbody == 14 and model.nq == 15 and model.nv == 14


def test_authors_ant_xml_rejects_unexpected_models() -> None:
    with pytest.raises(ValueError, match="torso"):
        ant.authors_ant_xml("<mujoco><worldbody/></mujoco>")
    with pytest.raises(ValueError, match="crippled must be one of"):
        ant.authors_ant_xml("<mujoco/>", disabled=True, crippled="middle")
    with pytest.raises(ValueError, match="crippled='back'"):
        ant.authors_ant_xml("<mujoco/>", True, authors_motor_order=True, crippled="front_left")


def assert_third_body(env_id: str, crippled: dict[str, list[float]]) -> Any:
    """``env_id`` is the authors' ant with the legs of the hips in ``crippled`` (hip -> the leg's
    x, y on the torso) shortened and their hip and ankle motors at gear 1, the rest as the ant's;
    returns its model."""
    model = gym.make(env_id).unwrapped.model  # type: ignore[attr-defined]
    weak = {j for hip in crippled for j in (hip, hip.replace("hip", "ankle"))}
    assert motor_gears(model) == {j: 1.0 if j in weak else 30.0 for j in JOINTS}
    assert motor_joints(model) == list(JOINTS)
    full, short = (0.2, 0.4, 0.2, 0.08), (0.1, 0.2, 0.1, 0.08)
    for hip in ("hip_1", "hip_2", "hip_3", "hip_4"):
        assert leg_geometry(model, hip) == pytest.approx(short if hip in crippled else full)
    for hip, x_y in crippled.items():
        np.testing.assert_allclose(model.body_pos[model.joint(hip).bodyid[0]], [*x_y, 0])
    env = gym.make(env_id)
    assert env.spec is not None and env.spec.max_episode_steps == ant.HORIZON
    assert env.observation_space.shape == (111,)
    return model


def test_validation_ant_cripples_one_plus_y_leg_only() -> None:
    """A third body for choosing settings: front_left_leg (+x, +y) shortened and at gear 1, as
    the disabled ant's two -y legs are; every other leg, gear and the physics as the ant's."""
    validation = assert_third_body(VALIDATION_ANT, {"hip_1": [0.2, 0.2]})
    np.testing.assert_array_equal(validation.geom_friction[:, 0], 1.5)
    assert (validation.nbody, validation.nq, validation.nv) == (14, 15, 14)


def test_rear_validation_ant_cripples_the_two_minus_x_legs_only() -> None:
    """A harder third body: front_right_leg (-x, +y) and back_leg (-x, -y) shortened and at
    gear 1; it shares back_leg with the disabled ant, whose other crippled leg is at +x."""
    assert_third_body(REAR_ANT, {"hip_2": [-0.2, 0.2], "hip_3": [-0.2, -0.2]})


def test_terminating_ant_ends_where_the_torso_leaves_0_2_to_1_and_is_ant_v0_before() -> None:
    env, base_env = gym.make(TERMINATING_ANT), gym.make(ANT)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(20)]
    # in range, the two ants are one env: same observations and rewards, no termination
    for x, y in zip(rollout(env, 3, actions), rollout(base_env, 3, actions), strict=True):
        np.testing.assert_array_equal(x, y)
    base: Any = env.unwrapped
    qpos = base.data.qpos.copy()
    qpos[2] = 1.2  # a jump; below 0.2 the floor pushes the torso (radius 0.25) back up
    base.set_state(qpos, np.zeros(base.model.nv))
    assert base._healthy_z_range == (0.2, 1.0)
    terminated, truncated = env.step(ZERO_ACTION)[2:4]
    assert terminated and not truncated
    base_copy: Any = base_env.unwrapped
    base_copy.set_state(qpos, np.zeros(base_copy.model.nv))
    assert not base_env.step(ZERO_ACTION)[2]  # Ant-v0 itself never terminates


def test_terminating_ant_random_policy_lives_to_its_time_limit() -> None:
    # What benchmarks.imitation's RANDOM_LEVEL_FROM relies on: a random policy plays Ant-v0.
    env = gym.make(TERMINATING_ANT)
    env.action_space.seed(1)
    for seed in range(3):
        env.reset(seed=seed)
        for _ in range(500):
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            assert not terminated
        assert truncated


# --- the earlier pair (AntGymnasium-v0, DisabledAntGymnasium-v0): Gymnasium's Ant-v5 ----------


def test_gymnasium_ant_never_terminates_even_when_flipped() -> None:
    env = gym.make(GYM_DISABLED_ANT)
    env.reset(seed=0)
    base = env.unwrapped
    qpos = base.data.qpos.copy()  # type: ignore[attr-defined]
    qpos[2] = 0.05  # torso below the healthy range that would end an Ant-v5 episode
    base.set_state(qpos, base.data.qvel.copy())  # type: ignore[attr-defined]
    assert not base.is_healthy  # type: ignore[attr-defined]
    for _ in range(5):
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        assert not terminated and not truncated
        assert info["reward_survive"] == 0.0


@pytest.mark.parametrize("env_id", [GYM_ANT, GYM_DISABLED_ANT])
def test_gymnasium_ant_reward_components(env_id: str) -> None:
    env = gym.make(env_id)
    env.reset(seed=0)
    env.action_space.seed(1)
    for _ in range(20):
        _, reward, _, _, info = env.step(env.action_space.sample())
        parts = info["reward_forward"] + info["reward_ctrl"] + info["reward_contact"]
        assert reward == pytest.approx(parts, rel=1e-6, abs=1e-9)
        assert info["reward_survive"] == 0.0
        assert info["reward_forward"] == pytest.approx(info["x_velocity"])
    # 13 qpos without x, y plus 14 qvel: no contact forces in the observation.
    assert env.observation_space.shape == (27,)
    assert motor_gears(env.unwrapped.model)["hip_1"] == 150.0  # type: ignore[attr-defined]


def test_gymnasium_disabled_ant_legs_are_short_and_weak() -> None:
    healthy = gym.make(GYM_ANT).unwrapped.model  # type: ignore[attr-defined]
    disabled = gym.make(GYM_DISABLED_ANT).unwrapped.model  # type: ignore[attr-defined]
    assert healthy.nbody == disabled.nbody and healthy.nu == disabled.nu

    def leg_lengths(model: Any, hip: str) -> tuple[float, float]:
        thigh_body = model.joint(hip).bodyid[0]
        ankle_body = int(np.flatnonzero(model.body_parentid == thigh_body)[0])
        thigh, ankle = (
            2 * model.geom_size[np.flatnonzero(model.geom_bodyid == b)[0], 1]
            for b in (thigh_body, ankle_body)
        )
        return float(thigh), float(ankle)

    for hip in ("hip_1", "hip_2", "hip_3", "hip_4"):
        shrunk = hip in ant_gymnasium.DISABLED_JOINTS
        for full, short in zip(leg_lengths(healthy, hip), leg_lengths(disabled, hip), strict=True):
            assert short == pytest.approx(full * (0.5 if shrunk else 1.0))
    for i in range(healthy.nu):
        joint = healthy.joint(healthy.actuator_trnid[i, 0]).name
        assert disabled.joint(disabled.actuator_trnid[i, 0]).name == joint
        ratio = disabled.actuator_gear[i, 0] / healthy.actuator_gear[i, 0]
        assert ratio == pytest.approx(1 / 30 if joint in ant_gymnasium.DISABLED_JOINTS else 1.0)
    assert {"hip_3", "ankle_3", "hip_4", "ankle_4"} == set(ant_gymnasium.DISABLED_JOINTS)


def test_gymnasium_disabled_ant_xml_rejects_unexpected_models() -> None:
    with pytest.raises(ValueError, match="back_leg"):
        ant_gymnasium.disabled_ant_xml("<mujoco><worldbody/></mujoco>")


@pytest.mark.parametrize("env_id", [MAZE_TRAIN, DISABLED_ANT, GYM_DISABLED_ANT, VALIDATION_SWIMMER])
def test_pickle_round_trip_keeps_configuration(env_id: str) -> None:
    env: Any = gym.make(env_id).unwrapped
    clone = pickle.loads(pickle.dumps(env))
    assert type(clone) is type(env)
    assert clone.observation_space == env.observation_space
    np.testing.assert_array_equal(clone.model.actuator_gear, env.model.actuator_gear)


def test_authors_ant_upside_down_rests_above_0_2_and_is_not_charged() -> None:
    # What docs/envs.md says of the source's "flipped" penalty: the torso is a sphere of radius
    # 0.25, so an ant on its back rests at z ~ 0.27 and the penalty does not fire.
    env = gym.make(ANT)
    env.reset(seed=0)
    base: Any = env.unwrapped
    qpos = base.init_qpos.copy()
    qpos[2], qpos[3:7] = 0.5, [0.0, 1.0, 0.0, 0.0]  # turned over about x
    base.set_state(qpos, np.zeros(base.model.nv))
    penalties = [env.step(ZERO_ACTION)[4]["reward_low_torso"] for _ in range(40)]
    assert base.data.xmat[1][8] < -0.95  # still upside down (torso z axis points down)
    assert 0.25 < base.data.qpos[2] < 0.3 and penalties == [0.0] * 40


# --- the held-out swimmers: Swimmer-v5 with a 1.5-long or a 0.7-long tail ---------------------


@pytest.mark.parametrize(
    ("env_id", "tail_length"), [(VALIDATION_SWIMMER, 1.5), (SHORT_SWIMMER, 0.7)]
)
def test_validation_swimmers_are_swimmer_v5_but_for_the_tail(
    env_id: str, tail_length: float
) -> None:
    held_out: Any = gym.make(env_id).unwrapped
    base: Any = gym.make("Swimmer-v5").unwrapped
    assert held_out.observation_space == base.observation_space
    assert held_out.action_space == base.action_space
    tail = held_out.model.body("back").id
    # Capsules of radius 0.1 and density 1000: mass = 1000·π·0.1²·(length + 4/3·0.1).
    np.testing.assert_allclose(
        held_out.model.body_mass[tail], 1000 * np.pi * 0.01 * (tail_length + 0.4 / 3), rtol=1e-6
    )
    np.testing.assert_allclose(base.model.body_mass[tail], 1000 * np.pi * 0.01 * (1 + 0.4 / 3))
    others = [i for i in range(base.model.nbody) if i != tail]
    np.testing.assert_array_equal(held_out.model.body_mass[others], base.model.body_mass[others])
    np.testing.assert_array_equal(held_out.model.actuator_gear, base.model.actuator_gear)
    # The same reset for the same seed; the same actions then move the two bodies differently.
    first, other = held_out.reset(seed=3)[0], base.reset(seed=3)[0]
    np.testing.assert_array_equal(first, other)
    action = np.array([0.5, -0.5], dtype=np.float32)
    _, r_held, *_ = held_out.step(action)
    obs_held = held_out.step(action)[0]
    base.step(action)
    obs_base = base.step(action)[0]
    assert np.isfinite(r_held) and not np.allclose(obs_held, obs_base)


def test_longer_tail_xml_rejects_an_unexpected_model() -> None:
    with pytest.raises(ValueError, match="'back' body"):
        swimmer.longer_tail_xml("<mujoco><worldbody/></mujoco>")
