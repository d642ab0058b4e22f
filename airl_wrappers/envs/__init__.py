"""Transfer environments of the AIRL paper, registered under the ``airl_wrappers`` namespace.

Importing this package registers them (entry points are strings, so MuJoCo is only imported
when an env is made)::

    import gymnasium as gym
    import airl_wrappers.envs  # noqa: F401

    env = gym.make("airl_wrappers/PointMazeTrain-v0")

or, without the import, ``gym.make("airl_wrappers.envs:airl_wrappers/PointMazeTrain-v0")``.

==============================================  =======  =========================================
id                                              horizon  what
==============================================  =======  =========================================
``airl_wrappers/PointMazeTrain-v0``             100      maze, way round on the left
``airl_wrappers/PointMazeTest-v0``              100      maze, way round on the right
``airl_wrappers/PointMazeValidation-v0``        100      maze, gaps at both ends (selection)
``airl_wrappers/PointMazeValidationMiddle-v0``  100      maze, a gap right of the goal (selection)
``airl_wrappers/Ant-v0``                        500      the authors' CustomAnt-v0 (gear 30)
``airl_wrappers/DisabledAnt-v0``                500      their DisabledAnt-v0: back legs crippled
``airl_wrappers/ValidationAnt-v0``              500      one +y leg crippled (selection)
``airl_wrappers/ValidationAntRear-v0``          500      both -x legs crippled (selection)
``airl_wrappers/TerminatingAnt-v0``             500      Ant-v0 ending outside z 0.2-1 (selection)
``airl_wrappers/ValidationSwimmer-v0``          1000     Swimmer-v5, tail 1.5 long (selection)
``airl_wrappers/ValidationSwimmerShort-v0``     1000     Swimmer-v5, tail 0.7 long (selection)
``airl_wrappers/AntGymnasium-v0``               500      earlier Ant-v0: on Ant-v5, gear 150
``airl_wrappers/DisabledAntGymnasium-v0``       500      earlier DisabledAnt-v0 (gear 150 -> 5)
==============================================  =======  =========================================
"""

from __future__ import annotations

from typing import Any

from gymnasium.envs.registration import register, registry

_SPECS: dict[str, tuple[str, int, dict[str, Any]]] = {
    "airl_wrappers/PointMazeTrain-v0": (
        "airl_wrappers.envs.point_maze:PointMazeEnv",
        100,
        {"variant": "train"},
    ),
    "airl_wrappers/PointMazeTest-v0": (
        "airl_wrappers.envs.point_maze:PointMazeEnv",
        100,
        {"variant": "test"},
    ),
    "airl_wrappers/PointMazeValidation-v0": (
        "airl_wrappers.envs.point_maze:PointMazeEnv",
        100,
        {"variant": "validation"},
    ),
    "airl_wrappers/PointMazeValidationMiddle-v0": (
        "airl_wrappers.envs.point_maze:PointMazeEnv",
        100,
        {"variant": "validation-middle"},
    ),
    "airl_wrappers/Ant-v0": ("airl_wrappers.envs.ant:AuthorsAntEnv", 500, {}),
    "airl_wrappers/DisabledAnt-v0": (
        "airl_wrappers.envs.ant:AuthorsAntEnv",
        500,
        {"disabled": True},
    ),
    "airl_wrappers/ValidationAnt-v0": (
        "airl_wrappers.envs.ant:AuthorsAntEnv",
        500,
        {"disabled": True, "crippled": "front_left"},
    ),
    "airl_wrappers/ValidationAntRear-v0": (
        "airl_wrappers.envs.ant:AuthorsAntEnv",
        500,
        {"disabled": True, "crippled": "rear"},
    ),
    # For choices about envs that terminate: Gymnasium's healthy-height rule, which the authors'
    # ant turns off. Its expert leaves the range (by jumping) in about half its episodes.
    "airl_wrappers/TerminatingAnt-v0": (
        "airl_wrappers.envs.ant:AuthorsAntEnv",
        500,
        {"terminate_when_unhealthy": True},
    ),
    # For choices about swimmers that must not look at Swimmer-v5, Table 2's env.
    "airl_wrappers/ValidationSwimmer-v0": (
        "airl_wrappers.envs.swimmer:ValidationSwimmerEnv",
        1000,
        {},
    ),
    "airl_wrappers/ValidationSwimmerShort-v0": (
        "airl_wrappers.envs.swimmer:ValidationSwimmerEnv",
        1000,
        {"tail_length": 0.7},
    ),
    # The ids the two ants above had until they became the authors' ant: the shipped
    # demonstrations and results of that time were made on these.
    "airl_wrappers/AntGymnasium-v0": ("airl_wrappers.envs.ant_gymnasium:AirlAntEnv", 500, {}),
    "airl_wrappers/DisabledAntGymnasium-v0": (
        "airl_wrappers.envs.ant_gymnasium:DisabledAntEnv",
        500,
        {},
    ),
}

ENV_IDS: tuple[str, ...] = tuple(_SPECS)


def register_envs() -> None:
    """Register the envs with Gymnasium; ids already registered are left as they are."""
    for env_id, (entry_point, horizon, kwargs) in _SPECS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=entry_point, max_episode_steps=horizon, kwargs=kwargs)


register_envs()

__all__ = ["ENV_IDS", "register_envs"]
