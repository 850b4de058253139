"""Gymnasium ids of the simulators; entry points are strings, so nothing heavy loads here."""

from gymnasium.envs.registration import register

register(
    id="PACTS/CubePacking-v0",
    entry_point="sim_bridge.envs.cube_packing:CubePackingEnv",
    max_episode_steps=400,
)
register(
    id="PACTS/PushBarrier-v0",
    entry_point="sim_bridge.envs.push_barrier:PushBarrierEnv",
    max_episode_steps=1000,
)
register(
    id="PACTS/RobosuitePickPlace-v0",
    entry_point="sim_bridge.envs.robosuite_tasks:PickPlaceEnv",
    max_episode_steps=1500,
)
register(
    id="PACTS/RobosuiteStack-v0",
    entry_point="sim_bridge.envs.robosuite_tasks:StackEnv",
    max_episode_steps=400,
)
