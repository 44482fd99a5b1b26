"""Learning happens: PPO from scratch learns to wait for a crossing car on a staged episode."""
from __future__ import annotations

import numpy as np
import torch as th
from conftest import WARMUP_S, staged

import arena
from egos.checkpoint import greedy_actions
from egos.learner import LearnerConfig, PPOConfig, make_learner

# The ego enters from the south as a car crosses from the west half a second earlier: at the
# limit (what a fresh policy's greedy "speed up" does) the ego hits it; waiting lets it pass.
CROSSING = staged(("ego_0", "ego", "S_N", WARMUP_S), ("veh_0", "honest", "W_E", WARMUP_S - 0.5))


class StagedEpisodes:
    """The env, with every reset staging the same episode (the learner resets with seeds only)."""

    def __init__(self, env, population) -> None:
        self.env, self.population = env, population

    def __getattr__(self, name):
        return getattr(self.env, name)

    def reset(self, seed=None, options=None):
        return self.env.reset(seed=seed, options={"population": self.population})


def greedy_drive(env, policy) -> tuple[str, float]:
    """The greedy policy's outcome on the staged episode and its lowest speed [m/s] (SUMO's)."""
    observations, _ = env.reset(seed=0)
    lowest = np.inf
    while env.agents:
        observations, _, _, _, infos = env.step(greedy_actions(policy, observations))
        if "ego_0" in env.agents:
            lowest = min(lowest, env.sim.sumo.vehicle.getSpeed("ego_0"))
    return infos["ego_0"]["outcome"], lowest


def test_ppo_from_scratch_learns_to_wait_for_a_crossing_car():
    """8,000 agent steps (about 270 episodes) of PPO from a fresh policy: the greedy policy that
    ran into the crossing car before learning now stops for it and crosses behind it.
    The observation is the ego frame (positions relative to the ego, at 50 m scale). Seeded: this
    training seed learns it at this budget. Most seeds reach sampled drives that succeed at this
    budget while their greedy policy still goes early or only slows (results/learned_egos.md).
    Which seeds learn moves with the last bit of the rollouts' arithmetic: with the critic's
    values batched once per rollout (egos.inference.Sampler.values), of seeds 0-4 only 2 stopped
    by 8,000 steps and 0 by 16,000 (the others at most slowed); with per-step values seeds 4, 6
    and 7 of 0-11 stopped by 8,000, and with the earlier torch sampler seed 0 of 0-2."""
    env = StagedEpisodes(arena.parallel_env(n_egos=1, observation={"frame": "ego", "position_scale_m": 50.0,
                                                                   "extra_fields": ["present"]}), CROSSING)
    config = LearnerConfig(ppo=PPOConfig(n_steps=256, batch_size=64, n_epochs=10, learning_rate=1e-3, ent_coef=0.0,
                                         reward_scale=0.01))
    before = th.get_num_threads()
    th.set_num_threads(1)
    try:
        model = make_learner(config, env, seed=2, layout=env.layout.describe())
        untrained, _ = greedy_drive(env, model.policy)
        model.learn(total_timesteps=8_000)
        learned, lowest = greedy_drive(env, model.policy)
    finally:
        th.set_num_threads(before)
        env.close()
    assert untrained == "collision"
    assert learned == "success" and lowest < 1.0, (learned, lowest)  # it stopped and let the car pass
