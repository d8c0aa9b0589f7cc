"""Render the README images: PurlCarry's experiment 1 done by a scripted policy, and three
random PurlPickAndPlace starts, as strips of frames rendered by the environments.

    python examples/render_strip.py [--out docs/images] [--width 320] [--height 240]

The scripted policy is deliberately simple (not the paper's planner): it picks a platform pose
beside the target stand, solves the arm's closed-form IK for a top-down placement there,
drives to that pose with the Lyapunov posture law (docs/papers/purl2.md §6) while the lift and the arm
move to the planned configuration, opens the gripper and lifts the arm clear.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import gymnasium as gym
import numpy as np

import purl_gym  # noqa: F401  (registers the ids)
from purl_gym import kinematics
from purl_gym.envs import split_observation
from purl_gym.tasks.base import CUBE_SIZE
from purl_gym_agents.control.posture import FAST_GAINS, posture_controller


def plan_placement(env, target: np.ndarray, side_distance: float = 0.40):
    """Platform pose beside the stand and arm configuration that put the cube at ``target``.

    The platform stands square to the stand with the target on its left (waist at +90 deg),
    its wheels 3.5 cm clear of the stand; the cube is placed top-down, so the fingertips, flush
    with the cube's far face, are half a cube below its centre.
    """
    p = env.params
    start = env.robot.state().platform_pose
    # Square to the (axis-aligned) stand, the heading nearest the bearing of the target.
    bearing = math.atan2(target[1] - start[1], target[0] - start[0])
    heading = round(bearing / (math.pi / 2)) * (math.pi / 2)
    left = np.array([-math.sin(heading), math.cos(heading)])
    xy = target[:2] - side_distance * left
    lift = p.lift_range[0]
    tool_world = np.array([target[0], target[1], target[2] - CUBE_SIZE / 2])
    rel = tool_world - np.array([xy[0], xy[1], lift])
    c, s = math.cos(heading), math.sin(heading)
    local = np.array([c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1], rel[2]])
    arm = kinematics.arm_inverse_kinematics(local, p, approach_elevation=-math.pi / 2)
    lo, hi = p.arm_limits
    if np.any(arm < lo) or np.any(arm > hi):
        raise ValueError(f"planned arm {np.degrees(arm)} deg is outside the joint limits")
    return np.array([xy[0], xy[1], heading]), lift, arm


def carry_policy(env, obs):
    """Yield actions that carry the held cube onto the target stand and let it go.

    Phases: drive to a waypoint 0.6 m short of the placement pose (so the last stretch is
    straight and the chassis passes clear of the stand), drive to the placement pose while the
    lift and the arm reach the planned configuration, open the gripper, lift the arm clear.
    """
    u = env.unwrapped
    goal_pose, lift_goal, arm_goal = plan_placement(u, obs["desired_goal"].astype(float))
    back = 0.6 * np.array([math.cos(goal_pose[2]), math.sin(goal_pose[2]), 0.0])
    waypoint = goal_pose - back
    p = u.params
    limits = np.array(p.arm_velocity_limit)
    phase, wait = "approach", 0
    while True:
        f = split_observation(obs, "carry")
        c, s = f["heading_cos_sin"]
        pose = (float(f["platform_position"][0]), float(f["platform_position"][1]), math.atan2(s, c))
        target = waypoint if phase == "approach" else goal_pose
        e = math.hypot(pose[0] - target[0], pose[1] - target[1])
        heading_error = (target[2] - pose[2] + math.pi) % (2 * math.pi) - math.pi
        if phase == "approach" and e < 0.05:
            phase = "drive"
        if e > 0.005:
            nu, omega = posture_controller(pose, target, FAST_GAINS, params=None)
        else:  # alpha is undefined at e = 0: turn on the spot only
            nu, omega = 0.0, 3.0 * heading_error
        lift_rate = float(np.clip(2.0 * (lift_goal - f["lift_height"][0]),
                                  -p.lift_speed_limit, p.lift_speed_limit))
        arm_rates = np.clip(2.0 * (arm_goal - f["arm_position"]), -limits, limits)
        settled = (phase == "drive" and e < 0.01 and abs(heading_error) < 0.02
                   and np.abs(arm_goal - f["arm_position"]).max() < 0.01)
        opening = 0.0
        if settled:
            phase = "release"
        if phase == "release":
            opening, wait = 2 * p.finger_travel, wait + 1
            if wait > 10:
                phase = "clear"
        if phase == "clear":
            nu, omega = 0.0, 0.0
            opening, lift_rate = 2 * p.finger_travel, p.lift_speed_limit
            arm_rates = np.zeros(5)
        obs = yield u.action_from_command(nu, omega, lift_rate, arm_rates, opening)


def run_carry(env, scenario="exp1", shots=(), max_steps=500):
    """Run the scripted Carry policy; returns (the last info, frames rendered at steps ``shots``)."""
    obs, info = env.reset(seed=0, options={"scenario": scenario})
    policy = carry_policy(env, obs)
    action = next(policy)
    frames = [env.render()] if 0 in shots else []
    for step in range(1, max_steps + 1):
        obs, _, terminated, truncated, info = env.step(action)
        if step in shots:
            frames.append(env.render())
        if terminated or truncated:
            break
        action = policy.send(obs)
    return info, frames


def strip(frames: list[np.ndarray], gap: int = 4) -> np.ndarray:
    h = frames[0].shape[0]
    pad = np.full((h, gap, 3), 255, np.uint8)
    parts = []
    for f in frames:
        parts += [f, pad]
    return np.concatenate(parts[:-1], axis=1)


def main() -> None:
    import imageio.v3 as iio

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/images")
    parser.add_argument("--width", type=int, default=320)
    parser.add_argument("--height", type=int, default=240)
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    size = {"render_width": args.width, "render_height": args.height}

    camera = {"distance": 2.7, "yaw": -135.0, "pitch": -30.0, "target": (0.75, 0.8, 0.5)}
    env = gym.make("PurlCarry-v0", render_mode="rgb_array", camera=camera, **size)
    info, frames = run_carry(env, shots=(0, 30, 60, 95, 130), max_steps=130)
    env.close()
    path = out / "purl_carry_exp1.png"
    iio.imwrite(path, strip(frames))
    print(f"{path}: experiment 1, success {info['is_success']}, distance {info['distance']:.3f} m")

    shots = []
    for seed in range(3):
        env = gym.make("PurlPickAndPlace-v0", render_mode="rgb_array", **size)
        env.reset(seed=seed)
        shots.append(env.render())
        env.close()
    path = out / "purl_pick_and_place_starts.png"
    iio.imwrite(path, strip(shots))
    print(f"{path}: three random PickAndPlace starts (cube on the near table, target on the far one)")


if __name__ == "__main__":
    main()
