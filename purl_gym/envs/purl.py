"""The registered PURL-II environments: one class per task, each documented in full.

Each class's docstring is the single description of its id (spaces, rewards, episode end,
arguments, version history); ``purl-gym info`` and the documentation read them. The ids are
registered when :mod:`purl_gym` is imported, with ``max_episode_steps`` from the task.
"""

from __future__ import annotations

from typing import Any

from purl_gym import MAX_EPISODE_STEPS
from purl_gym.envs.core import PurlEnv

__all__ = ["PurlCarryEnv", "PurlNavigateEnv", "PurlPickAndPlaceEnv", "PurlReachEnv"]

_COMMON_DOC = """
    **Action space** ``Box(-1, 1, (9,), float32)``, scaled to the physical limits of the
    geometry (:attr:`PurlEnv.action_scale`; ``purl2`` values):

    ====  ===========================================  ==========================================
    i     ``control_type="joints"`` (default)           ``control_type="twist"``
    ====  ===========================================  ==========================================
    0     right wheel rate, +-12 rad/s                  forward speed nu, +-0.9 m/s
    1     left wheel rate, +-12 rad/s                   yaw rate omega, +-4 rad/s (*)
    2     lift speed, +-0.25 m/s                        same
    3-7   q1..q5 rates, +-(1.5, 1.5, 1.5, 2, 2) rad/s   same
    8     gripper opening target, -1 closed .. +1 0.08 m open                 same
    ====  ===========================================  ==========================================

    (*) a twist that needs a wheel beyond 12 rad/s is scaled down, curvature kept. Entries
    outside [-1, 1] are clipped; NaN or inf raises ``ValueError``, entries that are no real
    numbers (bools, complex numbers, text) :class:`~purl_gym.validation.InputTypeError` (a
    ``ValueError`` too). Wheel-rate targets are
    tracked by the paper's incremental PID on motor torque (``wheel_control="pid"``) or by
    PyBullet's velocity motors (``"motor"``) with the wheeled base; lift and arm rates are
    integrated into joint-limited position targets. Convert physical commands with
    :meth:`PurlEnv.action_from_command` / :meth:`PurlEnv.command_from_action`.

    **Observation space** ``Dict(observation, achieved_goal, desired_goal)``, float32, finite
    bounds. ``observation`` starts with the robot's 28 entries
    (:data:`~purl_gym.robots.observation.ROBOT_OBSERVATION_FIELDS`): platform x, y (m); lift
    height z (m); cos, sin of the heading; forward speed (m/s), lift speed (m/s), yaw rate
    (rad/s); right, left wheel rates (rad/s); q1..q5 (rad); their rates (rad/s); finger opening
    (m) and its rate (m/s); tool point (m); tool-point velocity (m/s). Tasks with the cube add
    its position (3), quaternion (4), linear (3) and angular (3) velocity and its position
    relative to the tool point (3). Use :func:`~purl_gym.envs.spaces.split_observation` to read
    fields by name.

    **Episode end** ``terminated`` only on a physics failure (``info["physics_failure"]``);
    success does not end an episode. ``truncated`` after ``max_episode_steps``.

    **Info** ``is_success``, ``distance``, ``platform_path_length`` (m, sum of the platform's
    (x, y) displacement per step), ``joint_displacement_cost`` (sum over steps of
    ``dq^T dq`` with ``dq`` the change of the paper's configuration
    ``q = (x, y, z, theta, q1..q5)`` in one step, metres and radians, heading change wrapped),
    ``configuration_displacement`` (``(q - q_0)^T (q - q_0)``: the paper's cost (20) with unit
    weights between the reset state ``q_0`` and now, heading unwrapped), ``action_cost``
    (mean squared clipped action), ``action_clipped``, ``collision`` (1 when the robot
    touches anything but the cube, or the floor with a link other than its wheels and
    casters), ``physics_failure``, ``physics_failure_reason``, ``scenario``,
    ``reward_terms`` ({name: weighted value}) and the task's flags.

    **Arguments** (keywords of ``gym.make``)

    ``geometry``
        ``"purl2"`` (the physical robot, default), ``"paper-sim"`` (the paper's Figs. 10-12
        arm, a2 = a3 = 1 m) or a :class:`~purl_gym.parameters.RobotParameters`.
    ``control_type``
        ``"joints"`` (wheel rates, default) or ``"twist"`` (platform ``(nu, omega)``).
    ``base_model``
        ``"kinematic"`` (default: the virtual planar joints follow the unicycle exactly, ideal
        rolling without slip, the model the paper's planner and controller assume, about
        twice as fast to simulate) or ``"wheels"`` (the chassis rolls on its two wheels
        through contact and friction; slip can happen, as in the paper's experiments).
    ``wheel_control``
        With ``base_model="wheels"``: ``"pid"`` (default; the paper's incremental PID, eqs.
        38-39, on motor torque at every 4 ms sub-step) or ``"motor"`` (PyBullet's velocity
        motors).
    ``reward_type``
        ``"sparse"`` (default) or ``"dense"``; chooses the default ``reward_terms``.
    ``reward_terms``
        :class:`~purl_gym.rewards.RewardTerm` objects or ``(name, weight)`` pairs; the reward
        is their weighted sum. ``None``: the task's sparse or dense default.
    ``friction_range``, ``mass_scale_range``, ``wheel_radius_error``
        Domain randomisation drawn at every reset
        (:class:`~purl_gym.envs.randomisation.DynamicsRandomisation`): floor, table and cube
        friction from ``(low, high)`` within [0.01, 10]; every link's and the cube's mass and
        inertia scaled by factors from ``(low, high)`` within [0.1, 10]; the simulated wheel
        radius ``r (1 + u)``, ``u`` uniform in ``[-e, e]``, ``e`` in [0, 0.5), with controllers
        and action scaling keeping the nominal ``r`` (wheeled base: the robot is rebuilt, about
        20 ms per reset; kinematic base: the realised twist is scaled by ``1 + u``). ``None`` /
        0: off.
    ``observation_noise``
        Standard deviation of Gaussian noise on ``observation`` (not on the goals), in each
        field's units, at most 1: a float for all fields or a mapping field name -> std. 0: off.
    ``render_mode``
        ``None``, ``"rgb_array"`` (TinyRenderer, works headless) or ``"human"`` (PyBullet GUI;
        needs a display: a clear ``RuntimeError`` otherwise).
    ``render_width``, ``render_height``
        Frame size of ``rgb_array`` frames (pixels), default 480 x 360.
    ``camera``
        ``"fixed"`` (default: frames the start and the goal of each episode), ``"follow"``
        (looks at the platform wherever it goes) or a dict of :class:`~purl_gym.sim.Camera`
        arguments (``distance``, ``yaw``, ``pitch``, ``target``, ``follow``, ``fov``).
    ``robot``
        ``None`` (PURL-II, made from ``geometry``, ``control_type``, ``base_model`` and
        ``wheel_control``) or another :class:`~purl_gym.robots.protocol.Robot`, made but not
        built, whose action space, action mapping and observation fields then replace
        PURL-II's above (the four stay at their defaults; docs/architecture.md, "A new
        robot").

    ``disturbances``
        Names of seeded events mid-episode (:mod:`purl_gym.envs.disturbances`): ``"push"``
        (the platform displaced 0.1-0.3 m and turned up to 20 deg; every task),
        ``"goal-move"`` (the goal moves to another reachable one, a target with its stand;
        every task), ``"cube-shift"`` (the cube slides 3-8 cm on its table before the grasp;
        PickAndPlace), ``"cube-drop"`` (during transport the cube leaves the gripper and
        lands on the pick table, in Carry on a stand placed under the hand; Carry,
        PickAndPlace). They draw from a stream of their own seeded by ``reset(seed=...)``
        (the same events for every policy), and ``info["disturbances"]`` lists each event's
        step and size. ``()``: none, the env unchanged.

    All random draws (starts, goals, domain randomisation, noise) come from the env's
    ``np_random``, seeded by ``reset(seed=...)``; ``reset(seed=...)`` is bitwise
    deterministic, and envs pickle and deep-copy mid-episode.

    **Version history** v0: first release.
"""


class PurlReachEnv(PurlEnv):
    """``PurlReach-v0`` / ``PurlReachDense-v0``: bring the tool point to a 3-D goal point.

    **Description** The paper's simulations (Figs. 10-12) as a task: the whole body (platform,
    lift and arm) moves the tool point to ``desired_goal``.

    **Goals** ``achieved_goal`` = tool point (m), ``desired_goal`` = goal point (m).

    **Rewards** sparse (default): 0 on success (distance < 0.05 m), else -1. Dense:
    ``-distance`` (m).

    **Starting state** random: platform within 1 m of the origin, any heading and lift height,
    a random bent-elbow arm; goal: the tool point of a second random whole-body configuration
    0.5-2 m away (reachable by construction), at least 0.3 m above the floor. Presets
    ``reset(options={"scenario": "fig10" | "fig11" | "fig12"})`` with ``geometry="paper-sim"``.

    **Episode length** EPISODE_LENGTH.
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(task="reach", **kwargs)


class PurlCarryEnv(PurlEnv):
    """``PurlCarry-v0`` / ``PurlCarryDense-v0``: the paper's experiments.

    **Description** The 4 cm cube (0.1 kg) starts held in the gripper; carry it to the target
    and set it down on the 0.24 m stand under the target, released and at rest.

    **Goals** ``achieved_goal`` = cube centre (m), ``desired_goal`` = target (m).

    **Rewards** success when the cube centre is within 0.05 m of the target, no robot link
    touches it (``info["object_released"]``) and it moves slower than 0.05 m/s
    (``info["object_speed"]``). Sparse (default): 0 on success, else -1. Dense:
    ``-distance - 1 + success``.

    **Starting state** random: platform within 1 m of the origin, any heading and lift height,
    the arm around the experiments' posture (18, 60, 90, 0, 0) deg, the cube grasped (the
    gripper is closed on it during ``reset``: keep action[8] at -1 to hold it); target on a
    stand 1-3 m away, 0.42-0.97 m high, reachable (analytic IK). Presets
    ``reset(options={"scenario": "exp1" | "exp2"})``: platform at the origin heading +x, the
    arm at (18, 60, 90, 0, 0) deg, the lift setting the tool point to 1.30 m; target
    (1, 1.5, 0.5) or (3, 3, 0.5).

    **Episode length** EPISODE_LENGTH, enough for a planner to finish exp2 (4.2 m away).

    **Task flags in info** ``object_released``, ``object_grasped`` (both fingers touch the
    cube), ``object_speed`` (m/s).
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(task="carry", **kwargs)


class PurlPickAndPlaceEnv(PurlEnv):
    """``PurlPickAndPlace-v0`` / ``PurlPickAndPlaceDense-v0``: grasp, carry and place the cube.

    **Description** The cube lies on a table at a random place; grasp it, carry it to the
    second table and set it down at the target, released and at rest. The ``purl2`` lift
    (0.6-1.3 m) cannot bring the tool to the floor, so with that geometry the cube always
    starts on a table (0.45-0.8 m high); with ``geometry="paper-sim"``, whose arm reaches the
    floor, it starts on the floor in half the episodes.

    **Goals** ``achieved_goal`` = cube centre (m), ``desired_goal`` = target (m).

    **Rewards** success as in Carry. Sparse (default): 0 on success, else -1. Dense:
    ``-distance - 0.5 d(tool, cube) [until grasped] - 1 + success``.

    **Starting state** random: platform within 1 m of the origin, any heading and lift
    height, a random arm configuration, the gripper open; cube on a table 1.2-2.5 m away,
    target on another table 1-2.5 m away and 0.8 m or more from the first, both reachable
    (analytic IK). No paper scenario.

    **Episode length** EPISODE_LENGTH.

    **Task flags in info** ``object_released``, ``object_grasped``, ``object_speed``,
    ``ee_object_distance`` (m).
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(task="pick_and_place", **kwargs)


class PurlNavigateEnv(PurlEnv):
    """``PurlNavigate-v0`` / ``PurlNavigateDense-v0``: platform posture stabilisation.

    **Description** Drive the platform to the posture ``(x, y, theta)``: the job of the
    paper's Lyapunov controller (Aicardi et al.). Lift and arm still take actions.

    **Goals** ``(x, y, cos theta, sin theta)`` of the platform, achieved and desired.

    **Rewards** success when the position error is below 0.05 m and the heading error below
    0.1 rad. Sparse (default): 0 on success, else -1. Dense:
    ``-distance - 0.5 heading_error`` (m, rad).

    **Starting state** random: platform within 1 m of the origin, any heading, lift at its
    lowest, arm stowed; goal 0.5-2.5 m away with any heading. No paper scenario.

    **Episode length** EPISODE_LENGTH.

    **Task flags in info** ``heading_error`` (rad).
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(task="navigate", **kwargs)


for _cls, _task in ((PurlReachEnv, "reach"), (PurlCarryEnv, "carry"),
                    (PurlPickAndPlaceEnv, "pick_and_place"), (PurlNavigateEnv, "navigate")):
    _steps = MAX_EPISODE_STEPS[_task]
    _cls.__doc__ = _cls.__doc__.replace("EPISODE_LENGTH", f"{_steps} steps ({_steps * 0.04:g} s)") \
        + _COMMON_DOC
