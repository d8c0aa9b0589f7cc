"""Seeded disturbances: events that change the world under a policy mid-episode.

An env made with ``disturbances=("push", ...)`` draws, at every reset, one event per name
from a random stream of its own, seeded from the reset seed and independent of the env's
other streams (``np_random``), so every policy meets the same disturbance on the same seed;
an env without disturbances draws nothing and behaves exactly as before. Each event happens
at the start of its step (before that step's action), and ``info["disturbances"]`` lists
every event of the episode so far with its step and size.

``push``
    The platform is displaced 0.1-0.3 m in a random direction and turned by up to 20 degrees
    (with the wheeled base through the physics, as an impulse that friction brings to rest
    about there, :meth:`~purl_gym.robots.purl2.Purl2Robot.push`; the size recorded is the
    one asked for). Steps 20-60.
``goal-move``
    The goal moves to another reachable goal the task's own sampler draws (the same for every
    policy; :mod:`purl_gym.envs.goal_move`): Reach and Navigate a goal drawn for the episode's
    start, Carry and PickAndPlace another placement of the target, its stand and marker with
    it (``skipped`` where the cube already rests on the target). Steps 20-60; PickAndPlace
    60-160.
``cube-shift``
    Before the grasp, the cube slides 3-8 cm across its table in a random direction (clipped
    so that it stays on the table, 3 cm from its edges; the recorded size is the slide made).
    Steps 10-40; nothing happens if the robot already touches the cube then.
``cube-drop``
    During transport the cube leaves the gripper and lands where it can be picked again: in
    PickAndPlace on the pick table, in Carry on a stand placed under where it left the hand
    (:mod:`purl_gym.envs.cube_drop`, which defines "in transport"). The seeded step (Carry
    10-60, PickAndPlace 100-180) is the first at which it may happen; it happens at the first
    step from there at which the cube is in transport and a landing place clears the robot
    (``step``, with the seeded one as ``scheduled``), or, where that never comes by step 200
    (PickAndPlace 320), is recorded at that step as ``skipped``. Its size: ``from`` (where it left the hand), ``to`` (where
    it landed), ``fall`` and Carry's ``stand`` (``x, y, top``).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from purl_gym.envs.cube_drop import build_stand, drop_cube
from purl_gym.envs.goal_move import move_goal
from purl_gym.tasks.base import CUBE_SIZE, TABLE_SIZE

__all__ = ["APPLIES_TO", "DISTURBANCES", "Disturbances", "apply_event", "known_names", "valid_names"]

APPLIES_TO: dict[str, tuple[str, ...]] = {
    "push": ("reach", "navigate", "carry", "pick_and_place"),
    "goal-move": ("reach", "navigate", "carry", "pick_and_place"),
    "cube-shift": ("pick_and_place",),
    "cube-drop": ("carry", "pick_and_place"),
}
"""The tasks each disturbance applies to."""
DISTURBANCES = tuple(APPLIES_TO)
"""The disturbance names."""
_STEPS = {"push": (20, 60), "goal-move": (20, 60), "cube-shift": (10, 40), "cube-drop": (10, 60)}
"""The range of each disturbance's seeded step (both ends included)."""
_TASK_STEPS = {("goal-move", "pick_and_place"): (60, 160), ("cube-drop", "pick_and_place"): (100, 180)}
"""The ranges of a task that differ from :data:`_STEPS`."""
_LAST_STEP = {("cube-drop", "carry"): 200, ("cube-drop", "pick_and_place"): 320}
"""The last step at which an event that waits for its state may happen (the others happen at
their seeded step)."""
_SALT = 0x5D157
"""Mixed with the reset seed: the disturbance stream differs from ``np_random``'s."""


def _valid() -> str:
    """The disturbance names with the tasks each applies to, for error messages."""
    return "; ".join(f"{n} ({', '.join(t)})" for n, t in APPLIES_TO.items())


def known_names(names: Sequence[str]) -> None:
    """``ValueError`` naming the valid ones (and their tasks) for a name that is no
    disturbance of any task."""
    for name in names:
        if name not in APPLIES_TO:
            raise ValueError(f"disturbances: unknown name {name!r}; valid (tasks): {_valid()}")


def valid_names(names: Any, task: str) -> tuple[str, ...]:
    """The checked names, or ``ValueError`` naming the valid ones and their tasks."""
    if isinstance(names, str):
        names = (names,)
    names = tuple(names)
    known_names(names)
    valid = _valid()
    for name in names:
        if task not in APPLIES_TO[name]:
            raise ValueError(f"disturbances: {name!r} does not apply to the {task!r} task; "
                             f"valid (tasks): {valid}")
    if len(set(names)) != len(names):
        raise ValueError(f"disturbances: each name at most once, got {list(names)}")
    return names


class Disturbances:
    """The disturbances of one env: their schedule per episode, and the events so far.

    Parameters
    ----------
    names
        Names from :data:`DISTURBANCES` that apply to ``task``.
    task
        The env's task name.

    Raises
    ------
    ValueError
        On an unknown name, one that does not apply to ``task``, or a repeated name.
    """

    def __init__(self, names: Sequence[str], task: str) -> None:
        self.names = valid_names(names, task)
        self.task = task
        self.rng = np.random.default_rng(_SALT)
        self.pending: list[dict[str, Any]] = []
        self.events: list[dict[str, Any]] = []
        self.stand: int | None = None
        """Carry's stand of a dropped cube (a body only with ``cube-drop``)."""

    def build(self, sim: Any) -> None:
        """Create the bodies the disturbances need in a fresh simulation (Carry's stand of a
        dropped cube; none for the others: a world without them is the undisturbed one)."""
        self.stand = build_stand(sim) if "cube-drop" in self.names and self.task == "carry" \
            else None

    @property
    def surfaces(self) -> list[int]:
        """The static bodies the disturbances made (friction randomisation treats them as
        the tables)."""
        return [] if self.stand is None else [self.stand]

    def __bool__(self) -> bool:
        return bool(self.names)

    def schedule(self, seed: int | None) -> None:
        """Draw this episode's events (a new stream from ``seed``, or the stream's next draws
        for a reset without a seed)."""
        if seed is not None:
            self.rng = np.random.default_rng([seed, _SALT])
        drawn = []
        for name in self.names:
            lo, hi = _TASK_STEPS.get((name, self.task), _STEPS[name])
            step = int(self.rng.integers(lo, hi + 1))
            drawn.append({"name": name, "step": step, "draw": self.rng.uniform(size=3),
                          "until": _LAST_STEP.get((name, self.task), step)})
        self.restore({"drawn": drawn, "rng": self.rng.bit_generator.state})

    def snapshot(self) -> dict[str, Any]:
        """The episode's schedule as drawn and the stream's state (for a copy of the env)."""
        return copy.deepcopy({"drawn": getattr(self, "drawn", []),
                              "rng": self.rng.bit_generator.state})

    def restore(self, state: dict[str, Any]) -> None:
        """Start the episode's schedule of :meth:`snapshot` again, no event having happened."""
        self.drawn = copy.deepcopy(state["drawn"])
        self.rng.bit_generator.state = copy.deepcopy(state["rng"])
        self.pending, self.events = copy.deepcopy(self.drawn), []

    def happen(self, env: Any, step: int) -> None:
        """Make the events due at ``step`` happen in ``env`` (before the step's action) and
        record them in :attr:`events`; an event that waits for its state and has not happened
        by its last step is recorded there as ``skipped``."""
        for event in [e for e in self.pending if e["step"] <= step]:
            record = apply_event(env, event, step)
            if record is None and step < event["until"]:
                continue
            self.pending = [e for e in self.pending if e is not event]
            self.events.append(record or {"name": event["name"], "step": step,
                                          "scheduled": event["step"], "skipped": True})


def push_size(draw: np.ndarray) -> dict[str, float]:
    """The push of three uniform draws: distance 0.1-0.3 m, direction, turn within 20 deg."""
    return {"distance": 0.1 + 0.2 * float(draw[0]),
            "direction": math.pi * (2 * float(draw[1]) - 1),
            "turn": math.radians(20.0) * (2 * float(draw[2]) - 1)}


def shift_of(draw: np.ndarray, cube: np.ndarray, table: Sequence[float], half: float
             ) -> np.ndarray:
    """The cube's new centre: 3-8 cm in a drawn direction, kept ``half`` within the table's
    centre (per axis)."""
    distance = 0.03 + 0.05 * float(draw[0])
    phi = math.pi * (2 * float(draw[1]) - 1)
    new = np.array(cube, float)
    new[:2] += distance * np.array([math.cos(phi), math.sin(phi)])
    new[:2] = np.clip(new[:2], np.asarray(table[:2]) - half, np.asarray(table[:2]) + half)
    return new


def apply_event(env: Any, event: dict[str, Any], step: int) -> dict[str, Any] | None:
    """Make one scheduled event happen in ``env`` (a :class:`~purl_gym.envs.PurlEnv` between
    steps) at ``step``; returns its record for ``info`` (``name``, ``step``, a waiting event's
    ``scheduled`` step, and its size), or None for an event that waits (``cube-drop``)."""
    name, draw = event["name"], event["draw"]
    if name == "push":
        size = push_size(draw)
        dx = size["distance"] * math.cos(size["direction"])
        dy = size["distance"] * math.sin(size["direction"])
        env.robot.push(dx, dy, size["turn"])
    elif name == "goal-move":
        size = move_goal(env, np.random.default_rng([int(draw[0] * 2**31), _SALT]))
    elif name == "cube-shift":
        size = _shift_cube(env, draw)
    else:
        size = drop_cube(env, draw, env.disturbances.stand)
        if size is None:
            return None
    record: dict[str, Any] = {"name": name, "step": step}
    if event["until"] != event["step"]:
        record["scheduled"] = event["step"]
    return {**record, **size}


def _shift_cube(env: Any, draw: np.ndarray) -> dict[str, Any]:
    """Slide the resting cube across its table, unless the robot touches it."""
    task = env.task
    if env._last[1].get("object_released", 1.0) < 0.5:
        return {"skipped": True, "distance": 0.0}
    pos, orn = task._object_state[:2]
    table = env._episode.supports[0] or env._episode.object_pose[0]  # a cube on the floor
    new = shift_of(draw, np.asarray(pos), table, TABLE_SIZE / 2 - CUBE_SIZE / 2 - 0.03)
    task.sim.set_pose(task.object, tuple(new), tuple(orn))
    task.update()
    return {"skipped": False, "distance": float(math.dist(new[:2], pos[:2])),
            "to": [float(v) for v in new]}
