"""Gymnasium and PettingZoo environments over :class:`sortie.Sim`.

Both take a scenario path (or :class:`sortie.Scenario`) as their first argument; the UAVs the
agent(s) fly get the ``External`` planner, every other UAV keeps its own. Any shipped
scenario works::

    env = SortieEnv("scenarios/demo.ron")            # gymnasium.Env, the first UAV
    penv = SortieParallelEnv("scenarios/demo.ron")   # pettingzoo ParallelEnv, every UAV

**Action** (per agent): ``[speed m/s, turn rate rad/s]`` within the UAV's ``limits``
(``speed_min..speed_max``, ``±turn_rate_max``); the engine applies its acceleration limits.

**Observation** (per agent, float32, each entry within [-1.5, 1.5]): the goal's offset
(dx, dy) over the world's diagonal; cos and sin of the heading; speed over ``speed_max``;
commanded turn rate over ``turn_rate_max``; then the :data:`NEAREST` nearest range-sensor
detections, each (distance to the obstacle's boundary over the sensor range, sin and cos of
its bearing relative to the heading), padded with (1, 0, 0); and the share of the other UAVs
heard over the radio this tick.

**Reward** (per agent, per tick): progress, the decrease of the distance to the goal over
one tick's flight at ``speed_max`` (so about +1 per tick flying straight at it at full
speed); :data:`ARRIVAL_REWARD` on arrival; :data:`CRASH_PENALTY` subtracted on a crash.
**terminated** when the UAV arrived or crashed; **truncated** when the run ends otherwise
(its end condition or ``end.max_ticks``).

**Seeding**: ``reset(seed=s)`` runs the scenario with seed ``s`` (obstacle layouts, sensor
noise, every planner's stream); ``reset()`` without a seed draws the next seed from the
environment's generator, so a sequence of episodes repeats from its first seed.
"""

from __future__ import annotations

import math
from typing import Any, Optional, Sequence, Union

import numpy as np

from . import PathLike, Scenario, Sim

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError as e:  # pragma: no cover - an optional dependency
    raise ImportError("sortie.envs needs gymnasium: pip install './python[envs]'") from e

__all__ = ["SortieEnv", "SortieParallelEnv", "NEAREST", "ARRIVAL_REWARD", "CRASH_PENALTY"]

#: Range-sensor detections in an observation (the nearest first).
NEAREST = 4
#: Added on the tick a UAV arrives.
ARRIVAL_REWARD = 100.0
#: Subtracted on the tick a UAV crashes.
CRASH_PENALTY = 100.0
_BOUND = 1.5


class _Fleet:
    """The shared part: the scenario with the agents' UAVs flown externally, and their specs."""

    def __init__(self, scenario: Union[Scenario, PathLike], uavs: Optional[Sequence[int]]):
        base = scenario if isinstance(scenario, Scenario) else Scenario.load(scenario)
        spec = base.to_dict()
        ids = [u["id"] for u in spec["uavs"]]
        chosen = list(ids) if uavs is None else [int(u) for u in uavs]
        unknown = [u for u in chosen if u not in ids]
        if unknown or not chosen:
            raise ValueError(f"UAV ids {unknown or chosen} not in {base.name} (its UAVs: {ids})")
        overrides = {}
        self.specs = {}
        for index, u in enumerate(spec["uavs"]):
            if u["id"] in chosen:
                limits = u["limits"]
                start = u.get("initial_speed") or limits["speed_min"]
                overrides[f"uavs[{index}].planner"] = {"External": {"speed": float(max(start, limits["speed_min"])), "turn_rate": 0.0}}
                self.specs[u["id"]] = u
        self.scenario = base.with_overrides(overrides)
        self.ids = chosen
        world = spec["world"]
        self.diagonal = math.hypot(world["max"][0] - world["min"][0], world["max"][1] - world["min"][1]) or 1.0
        self.dt = float(spec["dt"])
        self.others = max(len(ids) - 1, 1)

    def sensor_range(self, uid: int) -> float:
        # Each sensor is {"Radar": {"range": …}}, {"RangeDisc": {"range": …}}, …
        ranges = [v.get("range") for s in self.specs[uid].get("sensors", []) for v in s.values() if isinstance(v, dict)]
        ranges = [r for r in ranges if isinstance(r, (int, float)) and r > 0]
        return float(max(ranges)) if ranges else 1.0

    def action_space(self, uid: int) -> "spaces.Box":
        lim = self.specs[uid]["limits"]
        low = np.array([lim["speed_min"], -lim["turn_rate_max"]], dtype=np.float32)
        high = np.array([lim["speed_max"], lim["turn_rate_max"]], dtype=np.float32)
        return spaces.Box(low, high, dtype=np.float32)

    def observation_space(self) -> "spaces.Box":
        n = 6 + 3 * NEAREST + 1
        return spaces.Box(-_BOUND, _BOUND, shape=(n,), dtype=np.float32)

    def observe(self, state: dict) -> np.ndarray:
        lim = self.specs[state["id"]]["limits"]
        gx, gy = state["goal"]
        h = state["heading"]
        obs = [
            (gx - state["x"]) / self.diagonal,
            (gy - state["y"]) / self.diagonal,
            math.cos(h),
            math.sin(h),
            state["speed"] / lim["speed_max"],
            state["turn_rate"] / lim["turn_rate_max"],
        ]
        reach = self.sensor_range(state["id"])
        hits = sorted(state["detections"], key=lambda d: (d[1], d[0]))[:NEAREST]
        for _, distance, cx, cy in hits:
            bearing = math.atan2(cy - state["y"], cx - state["x"]) - h
            obs += [min(distance / reach, 1.0), math.sin(bearing), math.cos(bearing)]
        obs += [1.0, 0.0, 0.0] * (NEAREST - len(hits))
        obs.append(len(state["neighbours"]) / self.others)
        return np.clip(np.array(obs, dtype=np.float32), -_BOUND, _BOUND)

    def distance(self, state: dict) -> float:
        gx, gy = state["goal"]
        return math.hypot(gx - state["x"], gy - state["y"])

    def reward(self, before: dict, after: dict) -> float:
        pace = self.specs[after["id"]]["limits"]["speed_max"] * self.dt
        r = (self.distance(before) - self.distance(after)) / pace
        if after["status"] == "arrived" and before["status"] != "arrived":
            r += ARRIVAL_REWARD
        if after["status"] == "crashed" and before["status"] != "crashed":
            r -= CRASH_PENALTY
        return float(r)


class SortieEnv(gym.Env):
    """One UAV of a scenario flown by a Gymnasium agent (the first UAV unless ``uav=`` names one)."""

    metadata = {"render_modes": []}

    def __init__(self, scenario: Union[Scenario, PathLike], uav: Optional[int] = None, *, record: bool = False):
        super().__init__()
        first = (scenario if isinstance(scenario, Scenario) else Scenario.load(scenario)).uavs[0][0]
        self._fleet = _Fleet(scenario, [first if uav is None else uav])
        self.uav = self._fleet.ids[0]
        self.action_space = self._fleet.action_space(self.uav)
        self.observation_space = self._fleet.observation_space()
        self._sim = Sim(self._fleet.scenario, record=record)
        self._state: Optional[dict] = None

    def _own(self, states: list) -> dict:
        return next(s for s in states if s["id"] == self.uav)

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        run_seed = seed if seed is not None else int(self.np_random.integers(0, 2**63 - 1))
        self._state = self._own(self._sim.reset(seed=run_seed))
        return self._fleet.observe(self._state), {"tick": 0, "seed": run_seed}

    def step(self, action):
        if self._state is None:
            raise RuntimeError("call reset() first")
        a = np.clip(np.asarray(action, dtype=np.float64), self.action_space.low, self.action_space.high)
        ended = self._sim.step({self.uav: (float(a[0]), float(a[1]))})
        state = self._own(self._sim.observe())
        reward = self._fleet.reward(self._state, state)
        self._state = state
        terminated = state["status"] in ("arrived", "crashed")
        truncated = ended and not terminated
        info = {"tick": self._sim.tick, "status": state["status"]}
        return self._fleet.observe(state), reward, terminated, truncated, info

    def finish(self, replay: Optional[PathLike] = None):
        """Ends the episode's run and returns it (:class:`sortie.Run`); ``replay`` writes it
        (make the environment with ``record=True``)."""
        return self._sim.finish(replay)


try:
    from pettingzoo import ParallelEnv
except ImportError:  # pragma: no cover - an optional dependency
    ParallelEnv = object  # type: ignore[misc,assignment]


class SortieParallelEnv(ParallelEnv):
    """Several UAVs of a scenario flown by PettingZoo agents ``uav_<id>`` (every UAV unless
    ``uavs=`` names them), all acting on the same tick."""

    metadata = {"render_modes": [], "name": "sortie_parallel_v0"}

    def __init__(self, scenario: Union[Scenario, PathLike], uavs: Optional[Sequence[int]] = None, *, record: bool = False):
        if ParallelEnv is object:
            raise ImportError("SortieParallelEnv needs pettingzoo: pip install './python[envs]'")
        self._fleet = _Fleet(scenario, uavs)
        self.possible_agents = [f"uav_{i}" for i in self._fleet.ids]
        self.agents: list[str] = []
        self._ids = dict(zip(self.possible_agents, self._fleet.ids))
        self._action_spaces = {a: self._fleet.action_space(self._ids[a]) for a in self.possible_agents}
        self._observation_spaces = {a: self._fleet.observation_space() for a in self.possible_agents}
        self._sim = Sim(self._fleet.scenario, record=record)
        self._states: dict[str, dict] = {}
        self._rng = np.random.default_rng()

    def observation_space(self, agent: str):
        return self._observation_spaces[agent]

    def action_space(self, agent: str):
        return self._action_spaces[agent]

    def _by_agent(self, states: list) -> dict:
        by_id = {s["id"]: s for s in states}
        return {a: by_id[i] for a, i in self._ids.items()}

    def reset(self, seed: Optional[int] = None, options: Optional[dict] = None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        run_seed = seed if seed is not None else int(self._rng.integers(0, 2**63 - 1))
        self._states = self._by_agent(self._sim.reset(seed=run_seed))
        self.agents = list(self.possible_agents)
        obs = {a: self._fleet.observe(self._states[a]) for a in self.agents}
        return obs, {a: {"seed": run_seed} for a in self.agents}

    def step(self, actions: dict[str, Any]):
        commands = {}
        for agent, action in actions.items():
            if agent not in self.agents:
                continue
            space = self._action_spaces[agent]
            a = np.clip(np.asarray(action, dtype=np.float64), space.low, space.high)
            commands[self._ids[agent]] = (float(a[0]), float(a[1]))
        ended = self._sim.step(commands)
        now = self._by_agent(self._sim.observe())
        obs, rewards, terms, truncs, infos = {}, {}, {}, {}, {}
        for agent in self.agents:
            before, after = self._states[agent], now[agent]
            obs[agent] = self._fleet.observe(after)
            rewards[agent] = self._fleet.reward(before, after)
            terms[agent] = after["status"] in ("arrived", "crashed")
            truncs[agent] = ended and not terms[agent]
            infos[agent] = {"tick": self._sim.tick, "status": after["status"]}
        self._states = now
        self.agents = [a for a in self.agents if not (terms[a] or truncs[a])]
        return obs, rewards, terms, truncs, infos

    def finish(self, replay: Optional[PathLike] = None):
        """Ends the run and returns it (:class:`sortie.Run`); ``replay`` writes it (``record=True``)."""
        return self._sim.finish(replay)
