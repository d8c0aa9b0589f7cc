"""The PURL-II paper's experiment in ``PurlCarry-v0`` with the planner policy (``purl-gym demo``).

:func:`run_demo` runs one of the paper's experiments (``exp1``, ``exp2``) as the Carry task,
records the run and returns :class:`DemoResult`; :func:`comparison` sets ours beside the
paper's reported numbers and :func:`write_images` writes an animated GIF and a PNG strip of
the run.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import imageio.v3 as iio
import numpy as np

import purl_gym  # noqa: F401  (registers the ids)
from purl_gym.files import atomic_path, write_text
from purl_gym_agents.papers.reproduction import wheel_distances
from purl_gym_agents.policies.planner import PlannerPolicy, measure

SCENARIOS = ("exp1", "exp2")
FRAME_SIZE = (400, 320)
"""Width and height of the GIF frames (pixels)."""
FRAME_EVERY = 4
"""Control steps between two GIF frames (0.16 s)."""
STRIP_FRAMES = 6
"""Frames of the PNG strip, evenly spread over the run."""
CAMERA = {"follow": True, "distance": 2.0, "yaw": -150.0, "pitch": -30.0, "fov": 56.0}
"""The frames' camera (the env's ``camera`` argument): it follows the platform, close enough
that the 4 cm cube shows, far enough that the platform and the raised arm stay in the frame."""
HOLD_STEPS = 25
"""Steps the run goes on after the first success, to show the cube stays put (1 s)."""


@dataclass
class DemoResult:
    """What one demo run measured.

    Attributes
    ----------
    scenario, base_model
        What was run.
    success
        ``info["is_success"]`` at the last step (the cube rests, released, at the target).
    steps, steps_to_success
        Steps run and the first step with success (``None`` if never).
    target, cube
        Target and the cube centre at the end: the point of action the task moves (m).
    release_tool, release_arm
        Tool point (m) and arm ``q1..q5`` (rad) when the gripper opened.
    heading
        Platform heading at the end (rad).
    wheel_distances
        Distances rolled by the right and the left wheel (m), by arc odometry of the observed
        platform poses.
    path_length
        ``info["platform_path_length"]`` (m).
    handover_weights
        Diagonal of ``W_m`` of the first plan (at the hand-over), or ``None``.
    wall_time
        Seconds the run took (rendering included).
    frames, frame_steps
        The recorded RGB frames (empty with ``--render``) and the step of each (0: the reset).
    control_dt
        The env's control step (s).
    """

    scenario: str
    base_model: str
    success: bool
    steps: int
    steps_to_success: int | None
    target: np.ndarray
    cube: np.ndarray
    release_tool: np.ndarray | None
    release_arm: np.ndarray | None
    heading: float
    wheel_distances: tuple[float, float]
    path_length: float
    handover_weights: np.ndarray | None
    wall_time: float
    frames: list[np.ndarray] = field(default_factory=list, repr=False)
    frame_steps: list[int] = field(default_factory=list, repr=False)
    control_dt: float = 0.04

    @property
    def error(self) -> np.ndarray:
        """Cube minus target (m)."""
        return self.cube - self.target


def run_demo(scenario: str = "exp1", base_model: str = "kinematic", render: bool = False,
             frame_every: int = FRAME_EVERY) -> DemoResult:
    """Run ``scenario`` in ``PurlCarry-v0`` with the planner policy and record it.

    Raises
    ------
    ValueError
        On an unknown scenario or base model, or a non-positive ``frame_every``.
    RuntimeError
        With ``render=True`` where no display is available (the environment's error).
    """
    if scenario not in SCENARIOS:
        raise ValueError(f"scenario must be one of {SCENARIOS}, got {scenario!r}")
    if not (isinstance(frame_every, int) and frame_every > 0):
        raise ValueError(f"frame_every must be a positive int, got {frame_every!r}")
    width, height = FRAME_SIZE
    env = gym.make("PurlCarry-v0", base_model=base_model,
                   render_mode="human" if render else "rgb_array",
                   render_width=width, render_height=height, camera=dict(CAMERA))
    tic = time.perf_counter()
    try:
        policy = PlannerPolicy(env.unwrapped)
        control_dt = float(env.unwrapped.control_dt)
        obs, info = env.reset(seed=0, options={"scenario": scenario})
        frames = [] if render else [env.render()]
        frame_steps = [] if render else [0]
        poses = [measure(obs, "carry").pose]
        release: tuple[np.ndarray, np.ndarray] | None = None
        weights, first_success, step, start = None, None, 0, True
        while True:
            action, _ = policy.predict(obs, episode_start=np.array([start]))
            start = False
            m = measure(obs, "carry")
            if release is None and action[8] > 0.0:  # the gripper opens: the cube is set down
                release = (m.ee.copy(), m.arm.copy())
            obs, _, terminated, truncated, info = env.step(action)
            step += 1
            poses.append(measure(obs, "carry").pose)
            weights = _handover_weights(policy) if weights is None else weights
            if info["is_success"] and first_success is None:
                first_success = step
            if not render and step % frame_every == 0:
                frames.append(env.render())
                frame_steps.append(step)
            held = first_success is not None and step - first_success >= HOLD_STEPS
            if terminated or truncated or held:
                break
    finally:
        env.close()
    half_track = env.unwrapped.params.half_track
    return DemoResult(
        scenario=scenario, base_model=base_model, success=bool(info["is_success"]), steps=step,
        steps_to_success=first_success, target=obs["desired_goal"].astype(float),
        cube=obs["achieved_goal"].astype(float),
        release_tool=None if release is None else release[0],
        release_arm=None if release is None else release[1],
        heading=float(poses[-1][3]), wheel_distances=wheel_distances(np.array(poses), half_track),
        path_length=float(info["platform_path_length"]), handover_weights=weights,
        wall_time=time.perf_counter() - tic, frames=frames,
        frame_steps=frame_steps, control_dt=control_dt)


def _handover_weights(policy: Any) -> np.ndarray | None:
    """``W_m`` of the plan the policy's first table move made at its hand-over, once made."""
    plan = policy.last_plan
    return None if plan is None else plan.weights_m.copy()


def image_names(scenario: str) -> tuple[str, str]:
    """File names of the GIF and the PNG strip of ``scenario``."""
    return f"demo_{scenario}.gif", f"demo_{scenario}_strip.png"


def record_name(scenario: str) -> str:
    """File name of the record of the images the demo wrote for ``scenario`` (their digests)."""
    return f"demo_{scenario}.json"


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def own_files(out: str | Path, scenario: str) -> list[str]:
    """The files of ``scenario`` in ``out`` that an earlier demo wrote and that are unchanged
    since: the images whose digests its record holds, and the record itself."""
    out = Path(out)
    try:
        digests = json.loads((out / record_name(scenario)).read_text())["sha256"]
        names = [n for n in image_names(scenario)
                 if (out / n).is_file() and digests.get(n) == _digest(out / n)]
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return []
    return [*names, record_name(scenario)]


def strip_image(frames: list[np.ndarray], labels: list[str], count: int = STRIP_FRAMES) -> np.ndarray:
    """``count`` of ``frames`` evenly spread over the run, side by side, each with its label
    above it, as one RGB image."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    picks = np.linspace(0, len(frames) - 1, min(count, len(frames))).round().astype(int)
    height, width = frames[0].shape[:2]
    label, dpi = 28, 100
    fig = Figure(figsize=(len(picks) * width / dpi, (height + label) / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    for k, i in enumerate(picks):
        ax = fig.add_axes((k / len(picks) + 0.001, 0, 1 / len(picks) - 0.002, height / (height + label)))
        ax.imshow(frames[i])
        ax.set_axis_off()
        fig.text((k + 0.5) / len(picks), 1 - 0.5 * label / (height + label),
                 labels[i], ha="center", va="center",
                 fontsize=11)
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()


def write_images(result: DemoResult, out: str | Path) -> tuple[Path, Path]:
    """Write ``demo_<scenario>.gif`` (every recorded frame), ``demo_<scenario>_strip.png``
    (:func:`strip_image`) and their record ``demo_<scenario>.json`` into ``out``; returns the
    paths of both images.

    Raises
    ------
    ValueError
        If the run recorded no frames (a ``--render`` run).
    """
    if not result.frames:
        raise ValueError("the run recorded no frames (it was shown in the GUI)")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    gif, strip = (out / name for name in image_names(result.scenario))
    steps, dt = result.frame_steps, result.control_dt
    period = (steps[1] - steps[0]) * dt if len(steps) > 1 else dt
    with atomic_path(gif) as tmp:
        iio.imwrite(tmp, np.stack(result.frames), duration=1000 * period, loop=0)
    labels = [f"step {n} ({n * dt:.1f} s)" for n in steps]
    with atomic_path(strip) as tmp:
        iio.imwrite(tmp, strip_image(result.frames, labels))
    record = {"written_by": "purl-gym demo", "scenario": result.scenario,
              "sha256": {p.name: _digest(p) for p in (gif, strip)}}
    write_text(out / record_name(result.scenario), json.dumps(record, indent=1) + "\n")
    return gif, strip


def comparison(result: DemoResult, reported: dict[str, Any]) -> list[tuple[str, str, str]]:
    """Rows ``(quantity, ours, paper)`` of the run beside the paper's reported numbers.

    The paper prints its wheel distances with the wheels' labels swapped
    (docs/papers/purl2.md §1), so they are shown in our labelling, (right, left). Quantities
    the paper does not report for the scenario show ``-``.
    """
    def vec(values: Any, digits: int = 2) -> str:
        return "(" + ", ".join(f"{v:.{digits}f}" for v in values) + ")"

    def paper(key: str, fmt: Any = vec) -> str:
        return fmt(reported[key]) if key in reported else "-"

    err = result.error
    wheels = reported.get("wheels_m")
    rows = [
        ("target (m)", vec(result.target), vec(result.target)),
        ("final point of action (m)", vec(result.cube, 3),
         paper("final_point_of_action") if "final_point_of_action" in reported
         else paper("reached")),
        ("error |per axis| (m)", vec(np.abs(err), 3), paper("final_error_m")),
        ("error (m)", f"{np.linalg.norm(err):.3f}",
         f"{reported['error_m']:.2f}" if "error_m" in reported
         else f"{np.linalg.norm(reported['final_error_m']):.2f}" if "final_error_m" in reported
         else "-"),
        ("final heading (deg)", f"{math.degrees(result.heading):.2f}",
         paper("heading_deg", lambda v: f"{v:.2f}")),
        ("arm q1..q3 at the release (deg)",
         "-" if result.release_arm is None else vec(np.degrees(result.release_arm[:3])),
         paper("arm_final_deg")),
        ("wheel distances right, left (m)", vec(result.wheel_distances),
         "-" if wheels is None else vec((wheels[1], wheels[0]), 1)),
        ("W_m (w_x, w_y, w_z) at the hand-over (1/m^2)",
         "-" if result.handover_weights is None else vec(result.handover_weights[:3]),
         paper("W")),
    ]
    return rows
