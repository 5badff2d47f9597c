"""sortie from Python: run scenarios, read results and replays, step a simulation.

Everything goes through the same Rust code as the ``sortie`` command line, so a run made
here writes the same replay bytes as ``sortie run`` for the same scenario and seed.

>>> import sortie
>>> run = sortie.run(sortie.Scenario.load("scenarios/demo.ron"), seed=1)
>>> run.metrics["success"]
1.0

Entry points: :class:`Scenario`, :func:`run`, :func:`load_results`, :class:`Replay`,
:class:`Sim`, :func:`batch`, and :mod:`sortie.envs` (Gymnasium / PettingZoo).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Optional, Union

import numpy as np
import pandas as pd

from . import _native
from ._native import ReplayError, ScenarioError

__all__ = [
    "Scenario",
    "ScenarioError",
    "ReplayError",
    "Run",
    "run",
    "load_results",
    "Replay",
    "Sim",
    "batch",
    "metric_units",
]
__version__ = _native.__version__

PathLike = Union[str, "os.PathLike[str]"]


def _ron(value: Any, top: bool = True) -> str:
    """A Python value as RON text for an override.

    A str is a bare word at the top (an enum variant's name: ``"Hybrid"``) and quoted inside
    a struct; ``{"External": {"speed": 25}}`` (one capitalised key) is the variant with
    fields ``External(speed: 25)``; other mappings are structs ``(field: value, …)``.
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "None"
    if isinstance(value, (int, float)):
        if isinstance(value, float) and not np.isfinite(value):
            raise ValueError(f"{value} is not a finite number")
        return repr(float(value)) if isinstance(value, float) else str(int(value))
    if isinstance(value, str):
        return value if top and value.isidentifier() else json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_ron(v, False) for v in value) + "]"
    if isinstance(value, Mapping):
        if len(value) == 1:
            (name, inner), = value.items()
            if isinstance(name, str) and name[:1].isupper() and name.isidentifier() and isinstance(inner, Mapping):
                return name + "(" + ", ".join(f"{k}: {_ron(v, False)}" for k, v in inner.items()) + ")"
        return "(" + ", ".join(f"{k}: {_ron(v, False)}" for k, v in value.items()) + ")"
    raise TypeError(f"cannot express {type(value).__name__} {value!r} as a scenario value")


class Scenario:
    """A validated scenario (a RON file's text and what it parses to).

    Load one with :meth:`load` or :meth:`from_str`; derive variants with
    :meth:`with_overrides`. Invalid input raises :class:`ScenarioError` with the same located
    message the CLI prints (file, line, column, field, what was expected).
    """

    __slots__ = ("_inner",)

    def __init__(self, inner: "_native.Scenario"):
        self._inner = inner

    @classmethod
    def load(cls, path: PathLike, *, allow_large: bool = False) -> "Scenario":
        """Loads and validates a scenario file."""
        return cls(_native.Scenario.load(os.fspath(path), allow_large))

    @classmethod
    def from_str(cls, text: str, origin: str = "<string>", *, allow_large: bool = False) -> "Scenario":
        """Parses and validates RON text; ``origin`` names it in error messages."""
        return cls(_native.Scenario.from_str(text, origin, allow_large))

    def with_overrides(self, overrides: Mapping[str, Any]) -> "Scenario":
        """A copy with fields overridden by path, as ``sortie run --set`` and experiments do.

        ``{"uavs[*].planner.Mpc.strategy": "Hybrid", "end.max_ticks": 500}``: ``[*]`` matches
        every element, ``[2]`` one. A path that matches nothing raises :class:`ScenarioError`
        naming the nearest fields.
        """
        sets = [f"{path}={_ron(value)}" for path, value in overrides.items()]
        return Scenario(self._inner.with_sets(sets))

    def check(self) -> None:
        """Validates the scenario again; raises :class:`ScenarioError` if it is invalid."""
        self._inner.check()

    @property
    def text(self) -> str:
        """The scenario's RON text (what a replay embeds)."""
        return self._inner.text

    @property
    def name(self) -> str:
        return self._inner.name

    @property
    def seed(self) -> int:
        """The scenario's own seed (a run's ``seed=`` overrides it)."""
        return self._inner.seed

    @property
    def uavs(self) -> list[tuple[int, str]]:
        """(id, planner name) of every UAV, in scenario order."""
        return list(self._inner.uavs)

    def to_dict(self) -> dict:
        """Every field of the scenario (defaults filled in), as plain Python values."""
        return json.loads(self._inner.to_json())

    def __repr__(self) -> str:
        return repr(self._inner)


@dataclass
class Run:
    """One finished run: the report ``sortie run --metrics`` writes, the run-level metrics a
    batch's ``results.jsonl`` has for it, and its events."""

    report: dict
    metrics: dict
    events: list
    replay_path: Optional[Path] = None

    @classmethod
    def _from_native(cls, finished: tuple, replay: Optional[PathLike]) -> "Run":
        report_json, metrics_json, events_json, data = finished
        path = None
        if replay is not None and data is not None:
            path = Path(replay)
            _native.write_atomically(os.fspath(path), data)
        return cls(json.loads(report_json), json.loads(metrics_json), [json.loads(e) for e in events_json], path)

    @property
    def uavs(self) -> pd.DataFrame:
        """One row per UAV: id, planner, status, arrival, path length, clearance, …"""
        return pd.DataFrame(self.report["uavs"]).set_index("id")

    @property
    def planner_metrics(self) -> pd.DataFrame:
        """One row per (UAV, planner figure): ``uav_id``, ``name``, ``value``, ``unit``."""
        df = pd.DataFrame(self.report.get("planner_metrics", []), columns=["uav_id", "name", "value"])
        units = metric_units()
        df["unit"] = [units.get(f"pm.{n}", "") for n in df["name"]]
        return df

    @property
    def outcome(self) -> str:
        return self.report.get("outcome", "")


def run(scenario: Union[Scenario, PathLike], seed: Optional[int] = None, replay: Optional[PathLike] = None) -> Run:
    """Runs a scenario to its end.

    ``seed`` overrides the scenario's seed; ``replay`` (a path) writes the MCAP replay there,
    byte-identical to ``sortie run SCENARIO --seed SEED --out PATH``.
    """
    if not isinstance(scenario, Scenario):
        scenario = Scenario.load(scenario)
    return Run._from_native(_native.run(scenario._inner, seed), replay)


def metric_units() -> dict[str, str]:
    """Every metric's unit by its results column name (``""`` for counts and ratios)."""
    return dict(_native.metric_units())


def _split_top_level(label: str) -> list[str]:
    """``a=1,b=(x: 1, y: 2)`` → ``["a=1", "b=(x: 1, y: 2)"]`` (commas inside brackets stay)."""
    parts, depth, start, quoted = [], 0, 0, False
    for i, ch in enumerate(label):
        if ch == '"':
            quoted = not quoted
        elif not quoted and ch in "([{":
            depth += 1
        elif not quoted and ch in ")]}":
            depth -= 1
        elif not quoted and depth == 0 and ch == ",":
            parts.append(label[start:i])
            start = i + 1
    parts.append(label[start:])
    return [p for p in parts if p]


def _axis_value(text: str) -> Any:
    """A variant label's value as a number when it is one, else the text."""
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def load_results(out_dir: PathLike) -> pd.DataFrame:
    """A batch folder's ``results.jsonl`` as a DataFrame, one row per run.

    Columns: ``experiment``, ``scenario``, ``scenario_name``, ``variant`` (the label),
    ``seed``, ``status``, ``error``, **one column per variant axis** (``speed``, ``method``, …
    with numbers as numbers; ``axis.<name>`` where the name is already a column, as in
    ``sortie export``'s runs.csv and SQLite ``runs`` table), then one column per metric. ``df.attrs["units"]`` maps
    each metric column to its unit, ``df.attrs["axes"]`` lists the axis columns.
    """
    path = Path(out_dir) / "results.jsonl"
    # A FIFO or device named results.jsonl would block or never end: only a regular file is read.
    if not path.is_file():
        raise ValueError(f"{path}: not a regular file (a batch folder written by `sortie batch` holds results.jsonl)")
    lines = []
    with open(path, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            if line.strip():
                try:
                    lines.append(json.loads(line))
                except json.JSONDecodeError as e:
                    raise ValueError(f"{path}:{n}: not a JSON line ({e})") from None
    fixed = ["experiment", "scenario", "scenario_name", "variant", "seed", "status", "error"]
    metric_names = {m for r in lines for m in (r.get("metrics") or {})}
    # As runs.csv names them: the axis's own name, or `axis.<name>` where that is a column.
    axes: dict[str, str] = {}
    for r in lines:
        for part in _split_top_level(r.get("variant") or ""):
            name = part.partition("=")[0]
            if "=" in part and name not in axes:
                axes[name] = f"axis.{name}" if name in fixed or name in metric_names else name
    rows = []
    for r in lines:
        row = {k: r.get(k) for k in fixed}
        for part in _split_top_level(r.get("variant") or ""):
            name, _, value = part.partition("=")
            if name in axes:
                row[axes[name]] = _axis_value(value)
        row.update(r.get("metrics") or {})
        rows.append(row)
    df = pd.DataFrame(rows, columns=fixed + list(axes.values()) + sorted(metric_names))
    units = metric_units()
    df.attrs["units"] = {c: units[c] for c in df.columns if c in units}
    df.attrs["axes"] = list(axes.values())
    return df


class Replay:
    """A replay file, read through the same integrity checks as ``sortie verify``.

    ``scenario`` (text), ``seed``, ``metadata``, ``channels`` (topic → schema),
    ``messages(topic)``; the recorded state as arrays: ``ticks`` (recorded tick numbers),
    ``uav_ids``, ``poses`` (ticks × UAVs × 3: x, y, heading), ``controls`` (ticks × UAVs × 2:
    speed, turn rate), ``status`` (ticks × UAVs: 0 flying, 1 arrived, 2 crashed; -1 absent);
    ``events`` and ``metrics`` decoded; ``plans`` (the ``/plans`` messages, decoded JSON).
    """

    def __init__(self, path: PathLike):
        self.path = Path(path)
        raw = _native.read_replay(os.fspath(self.path))
        self.library: str = raw["library"]
        self.metadata: dict = raw["metadata"]
        self.channels: dict = raw["channels"]
        self.encodings: dict = raw["encodings"]
        self.attachments: dict = raw["attachments"]
        self._messages: list = raw["messages"]
        run_meta = self.metadata.get("sortie.run", {})
        self.seed: int = int(run_meta["seed"]) if "seed" in run_meta else 0
        self.dt_s: float = int(run_meta.get("dt_ns", "0")) / 1e9
        self.scenario: str = self.attachments.get("scenario.ron", b"").decode("utf-8")
        states = raw["states"]
        ticks = sorted({s[0] for s in states})
        ids = sorted({s[1] for s in states})
        t_index = {t: i for i, t in enumerate(ticks)}
        u_index = {u: i for i, u in enumerate(ids)}
        self.ticks = np.array(ticks, dtype=np.int64)
        self.uav_ids = np.array(ids, dtype=np.int64)
        self.poses = np.full((len(ticks), len(ids), 3), np.nan)
        self.controls = np.full((len(ticks), len(ids), 2), np.nan)
        self.status = np.full((len(ticks), len(ids)), -1, dtype=np.int8)
        for tick, uid, x, y, heading, speed, turn, status in states:
            i, j = t_index[tick], u_index[uid]
            self.poses[i, j] = (x, y, heading)
            self.controls[i, j] = (speed, turn)
            self.status[i, j] = status

    def messages(self, topic: str) -> list[tuple[int, bytes]]:
        """(log time ns, payload) of every message on ``topic``, in file order."""
        return [(t, d) for top, t, d in self._messages if top == topic]

    def _json(self, topic: str) -> list:
        return [json.loads(d) for _, d in self.messages(topic) if self.encodings.get(topic) == "json"]

    @property
    def events(self) -> list[dict]:
        return self._json("/sortie/events")

    @property
    def metrics(self) -> Optional[dict]:
        m = self._json("/sortie/metrics")
        return m[-1] if m else None

    @property
    def plans(self) -> list[dict]:
        return self._json("/plans")

    @property
    def external_commands(self) -> list[dict]:
        """The commands an ``External`` run was given (``/external/commands``)."""
        return self._json("/external/commands")

    def verify(self, *, allow_large: bool = False) -> tuple[bool, str]:
        """Re-simulates from the embedded scenario, seed and recorded commands: (ok, message)."""
        return _native.verify(os.fspath(self.path), allow_large)

    def __repr__(self) -> str:
        return f"Replay({str(self.path)!r}, seed {self.seed}, {len(self.ticks)} recorded ticks, {len(self.uav_ids)} UAVs)"


class Sim:
    """A simulation stepped from Python.

    UAVs whose planner is ``External`` fly the ``(speed m/s, turn rate rad/s)`` commands given
    to :meth:`step`; every other UAV flies its own planner. The replay records the commands,
    so ``sortie verify`` re-simulates a stepped run without Python, byte for byte.

    >>> sim = Sim(Scenario.load("scenarios/demo.ron").with_overrides({"uavs[0].planner": "External"}), seed=1)
    >>> obs = sim.reset()
    >>> done = sim.step({1: (20.0, 0.05)})
    """

    def __init__(self, scenario: Union[Scenario, PathLike], seed: Optional[int] = None, *, record: bool = True):
        self.scenario = scenario if isinstance(scenario, Scenario) else Scenario.load(scenario)
        self.seed = seed
        self.record = record
        self.external_ids = [uid for uid, planner in self.scenario.uavs if planner == "external"]
        self._sim: Optional[_native.Sim] = None

    def reset(self, seed: Optional[int] = None) -> list[dict]:
        """Starts the run again (from tick 0, with ``seed`` if given); returns the observation."""
        if seed is not None:
            self.seed = seed
        self._sim = _native.Sim(self.scenario._inner, self.seed, self.record)
        return self.observe()

    def _live(self) -> "_native.Sim":
        if self._sim is None:
            raise RuntimeError("call reset() first")
        return self._sim

    def step(self, actions: Optional[Mapping[int, tuple[float, float]]] = None) -> bool:
        """One tick; ``actions`` maps external UAV ids to (speed, turn rate). True when ended."""
        commands = {int(k): (float(v[0]), float(v[1])) for k, v in (actions or {}).items()}
        strangers = sorted(set(commands) - set(self.external_ids))
        if strangers:
            raise ValueError(f"UAVs {strangers} are not flown by External (these are: {self.external_ids})")
        return self._live().step(commands)

    def observe(self) -> list[dict]:
        """Every UAV: id, x, y, heading, speed, turn_rate, status, goal, detections
        ((obstacle id, distance to boundary m, closest x, closest y) per range-sensor hit) and
        neighbours ((id, link quality) heard over the radio this tick)."""
        return self._live().observe()

    @property
    def tick(self) -> int:
        return self._live().tick

    @property
    def max_ticks(self) -> int:
        return self._live().max_ticks

    @property
    def done(self) -> bool:
        return self._sim is not None and self._sim.done

    def finish(self, replay: Optional[PathLike] = None) -> Run:
        """Ends the run (wherever it stands) and returns it; ``replay`` writes the MCAP file."""
        finished = self._live().finish()
        self._sim = None
        return Run._from_native(finished, replay)


def batch(
    experiment: PathLike,
    out: PathLike,
    *,
    jobs: Optional[int] = None,
    progress: Optional[Callable[[int, int, int], None]] = None,
    sortie_binary: Optional[PathLike] = None,
    extra_args: Iterable[str] = (),
) -> pd.DataFrame:
    """Runs an experiment with the ``sortie`` binary (``sortie batch``), reporting progress.

    ``progress(done, total, failed)`` is called as runs finish (wrap it around ``tqdm`` for a
    bar). Returns :func:`load_results` of ``out``. The binary is ``sortie_binary``, else
    ``$SORTIE_BIN``, else ``sortie`` on the PATH.
    """
    exe = os.fspath(sortie_binary or os.environ.get("SORTIE_BIN") or "sortie")
    cmd = [exe, "batch", os.fspath(experiment), "--out", os.fspath(out), *extra_args]
    if jobs is not None:
        cmd += ["--jobs", str(jobs)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    tail: list[str] = []
    assert proc.stdout is not None
    for line in proc.stdout:
        tail = (tail + [line])[-20:]
        if line.startswith("progress: ") and progress is not None:
            done_total, _, failed = line[len("progress: "):].partition(" runs, ")
            done, _, total = done_total.partition("/")
            progress(int(done), int(total), int(failed.split()[0]))
    if proc.wait() != 0:
        raise RuntimeError(f"sortie batch exited {proc.returncode}:\n{''.join(tail)}")
    return load_results(out)
