"""The Carry task's script: the held cube to the target, set down, released."""

from __future__ import annotations

from collections.abc import Sequence

from purl_gym_agents.policies.planner.measured import Measured
from purl_gym_agents.policies.planner.script import TaskScript, up
from purl_gym_agents.policies.planner.stages import Gripper, ToolMove
from purl_gym_agents.policies.planner.table_move import TableMove
from purl_gym_agents.policies.planner.tables import Table, table_under
from purl_gym_agents.policies.planner.tuning import TUNING

__all__ = ["CarryScript"]


class CarryScript(TaskScript):
    """A table move to :attr:`PlannerTuning.pre_height` above the target with the cube held,
    then the cube is lowered onto the stand by feedback on its observed position, released,
    and the open gripper withdraws upwards."""

    def start(self, m: Measured) -> None:
        stand = table_under(m.goal)
        self.offset = m.cube_offset.copy()  # cube minus tool point while held
        self._carry_to_target(m, [stand])

    def _carry_to_target(self, m: Measured, tables: Sequence[Table]) -> None:
        """Move the held cube above the target (``tables``: the stand first), lower it onto the
        target, let it go, withdraw the open gripper."""
        self.stages.append(TableMove(self.body, m.goal - self.offset + up(TUNING.pre_height), m,
                                     tables, None, low=m.goal[2] - self.offset[2],
                                     carrying=True))
        goal = self.goal
        self.stages += [ToolMove(self.body, goal + up(TUNING.place_drop), None, track_cube=True),
                        Gripper(self.open, 8),
                        ToolMove(self.body, goal - self.offset + up(TUNING.retreat), self.open,
                                 final=True)]
