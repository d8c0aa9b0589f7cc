"""The PickAndPlace task's script: grasp the cube from its table, then the Carry's placing."""

from __future__ import annotations

import enum
import math

import numpy as np

from purl_gym.tasks.base import CUBE_SIZE, TABLE_SIZE
from purl_gym_agents.policies.planner.carry import CarryScript
from purl_gym_agents.policies.planner.measured import Measured
from purl_gym_agents.policies.planner.script import up
from purl_gym_agents.policies.planner.stages import Gripper, Posture, Regulate, Together, ToolMove
from purl_gym_agents.policies.planner.table_move import TableMove
from purl_gym_agents.policies.planner.tables import chassis_half_width, table_under
from purl_gym_agents.policies.planner.tuning import TUNING

__all__ = ["Phase", "PickAndPlaceScript"]


class Phase(enum.Enum):
    """What the queued stages of a pick and place do; the phase changes as the queue runs
    empty."""

    GRASP = "grasp"
    """Move above the cube, descend, close the gripper."""
    MISSED = "missed"
    """The gripper closed on nothing: it opens again."""
    EXIT = "exit"
    """Back out along the pick table while the lift raises the cube."""
    PLACE = "place"
    """Carry the cube to the target and place it (the Carry's stages)."""


class PickAndPlaceScript(CarryScript):
    """A table move to above the cube, a descent with the fingers square to the cube's faces,
    closing (again from the start when the fingers closed on nothing), backing out along the
    table while the lift raises the cube, a table move to above the target, and the Carry's
    placing."""

    phase: Phase

    def start(self, m: Measured) -> None:
        self.pick_table = table_under(m.cube)
        self.target_table = table_under(m.goal)
        self._approach_cube(m)

    def advance(self, m: Measured) -> None:
        if self.phase is Phase.GRASP and m.gripper < 0.5 * CUBE_SIZE:  # closed on nothing
            self.stages.append(Gripper(self.open, 8))
            self.phase = Phase.MISSED
        elif self.phase is Phase.MISSED:
            self._approach_cube(m)
        elif self.phase is Phase.GRASP:
            self._back_out(m)
        elif self.phase is Phase.EXIT:  # out along the pick table: carry the cube to the target
            pick_zone = self.pick_table._replace(half=TABLE_SIZE / 2 + TUNING.pick_table_spread)
            self._carry_to_target(m, [self.target_table, pick_zone])
            self.phase = Phase.PLACE
        else:
            self.hold(m)

    def _approach_cube(self, m: Measured) -> None:
        """Move above the cube, descend with the fingers square to its faces, close."""
        spread = TUNING.pick_table_spread
        grasp = m.cube - up(CUBE_SIZE / 2 - TUNING.grasp_clearance)
        move = TableMove(self.body, grasp + up(TUNING.pre_grasp), m,
                         [self.pick_table, self.target_table], self.open, cube_yaw=m.cube_yaw,
                         reach=chassis_half_width(self.params) + TABLE_SIZE / 2 + spread,
                         low=grasp[2], spread=spread, elevations=TUNING.grasp_elevations)
        elevation = TUNING.top_down if move.candidate is None else move.candidate.elevation
        self.stages += [move, ToolMove(self.body, grasp + move.shift, self.open, elevation,
                                       align=True, tolerance=0.004),
                        Gripper(None, 6)]
        self.phase = Phase.GRASP

    def _back_out(self, m: Measured) -> None:
        """Back out along the table while the lift raises the cube: forwards when the target
        lies ahead, else backwards."""
        self.offset = m.cube_offset.copy()
        heading = np.array([math.cos(m.pose[3]), math.sin(m.pose[3])])
        ahead = float((m.goal[:2] - m.pose[:2]) @ heading) >= 0
        exit_pose = (*(m.pose[:2] + (1 if ahead else -1) * TUNING.exit * heading), m.pose[3])
        lift = min(m.pose[2] + TUNING.lift_off, self.params.lift_range[1])
        self.stages.append(Together(Regulate(exit_pose, self.body, 0.05, 0.1, None,
                                             reverse=not ahead, carrying=True),
                                    Posture(self.body, lift, m.arm, None)))
        self.phase = Phase.EXIT
