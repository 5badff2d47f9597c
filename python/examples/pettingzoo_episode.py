"""One PettingZoo parallel episode: every UAV of the demo flown by its own (random) agent."""
from pathlib import Path

from sortie.envs import SortieParallelEnv

root = Path(__file__).resolve().parents[2]
env = SortieParallelEnv(str(root / "scenarios/demo.ron"))
obs, infos = env.reset(seed=0)
returns = {a: 0.0 for a in env.possible_agents}
for agent in env.possible_agents:
    env.action_space(agent).seed(0)
while env.agents:
    actions = {a: env.action_space(a).sample() for a in env.agents}
    obs, rewards, terms, truncs, infos = env.step(actions)
    for a, r in rewards.items():
        returns[a] += r
print({a: round(r, 1) for a, r in returns.items()})
