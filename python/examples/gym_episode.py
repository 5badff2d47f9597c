"""One Gymnasium episode with a random policy on a shipped scenario."""
from pathlib import Path

from sortie.envs import SortieEnv

root = Path(__file__).resolve().parents[2]
env = SortieEnv(str(root / "scenarios/demo.ron"))
obs, info = env.reset(seed=0)
env.action_space.seed(0)
total, terminated, truncated = 0.0, False, False
while not (terminated or truncated):
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    total += reward
print(f"return {total:.1f} after {info['tick']} ticks, {info['status']}")
