"""Local adjustment, the policy's planner with the target in view: act if it is within reach
(reach measured from the target's 3D points, or from raw depth in the "uncorrected" ablation)
and, for deforming actions, the robot stands at the profile's offset; otherwise walk to a
standing pose that satisfies both.  The geometry (reach, standing poses) is in
:mod:`prompter_controller.local_adjustment`.
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from . import local_adjustment as LA
from . import navigation as NAV
from .policy_types import Decision, pose_key

REACH_SLACK = 0.1          # beyond reach by more than this: never worth an interaction, m
REACH_SHORTFALL = 0.3      # after "out of reach", ask this much more nearness of the depth, m
MIN_REACH = 0.3            # ... but never closer than this, m


class LocalAdjustment:
    """Acting on the target in view, or walking to where the arm reaches it (a part of
    ``policy.Policy``)."""

    def _reset_local_adjustment(self):
        self.stand = None                      # the standing pose being walked to (committed)
        self.stand_planner = ""
        self.offset_extra, self.reach_short = 0.0, 0.0
        self.bumped: Optional[tuple] = None    # pose where a move towards an interaction was blocked

    def _local_adjustment(self, frame, world, traversable, cls, action, instance, mask, pts) -> Optional[Decision]:
        x, y, yaw = frame.pose
        gap = LA.reach_distance(pts, (x, y))
        dist = gap if self.p.reach == "corrected" else LA.raw_reach_distance(mask, frame.depth)
        near = self._offset(action)
        margin = self.p.triangulated_margin if self.triangulated else self.p.reach_margin
        reach = max(MIN_REACH, self.profile.arm.reach - margin - self.reach_short)
        again = (pose_key(frame), action) in self.failed_at   # the same call from here would fail the same way
        if self.p.try_where_blocked and self.bumped == pose_key(frame):
            # blocked on the way to the standing pose, with the target in view: what stopped the
            # robot is most often the furniture the target stands on, so this is as near as it
            # gets; the arm's whole reach, not the margin kept for learned depth, decides
            reach = max(reach, self.profile.arm.reach - self.reach_short)
        if dist <= reach and gap >= near and not again:
            return Decision(action, mask=mask, instance=instance, planner="local_adjustment",
                            message=f"{cls} at {dist:.2f} m")
        profile = self.profile
        if self.offset_extra:
            interaction = profile.interaction.model_copy(
                update={"deform_offset": profile.interaction.deform_offset + self.offset_extra})
            profile = profile.model_copy(update={"interaction": interaction})
        if self.stand is None or self.stand_planner != "local_adjustment":
            self.stand = LA.standing_pose(pts, traversable, world.grid, frame.pose, frame.horizon_deg, profile,
                                          action, offset=self.p.interaction_offset, mode=self.p.reach, reach=reach)
            self.stand_planner = "local_adjustment"
            self.pending = []
        if self.pending:
            return Decision(self.pending.pop(0), planner="local_adjustment", message=f"facing {cls}")
        if self.stand is not None:
            d = self._go_to_stand(frame, world, traversable)
            if d is not None:
                return d
        if dist > reach:  # no pose known: walk towards the target's nearest point
            nearest = pts[np.argmin(np.hypot(pts[:, 0] - x, pts[:, 1] - y))]
            plan = NAV.plan_path(traversable, world.grid.cell(x, y), world.grid.cell(*nearest[:2]), world.grid,
                                 goal_radius_m=max(0.3, reach - 0.3))
            step = NAV.next_action(frame.pose, plan, self.profile) if plan is not None else None
            if step is not None:
                # committed to as a standing pose: its first turn may take the target out of
                # view, and map lookup, planning from the map, would turn straight back
                self.stand = LA.facing_pose(plan, nearest, frame.pose, frame.horizon_deg, self.profile)
                return self._move(step, "local_adjustment", plan, f"closer to the {cls}")
        if dist > reach + REACH_SLACK or again:
            # clearly beyond reach, or failed from here, and no way nearer from this map: set it
            # aside and explore
            return self._set_aside(frame, cls, instance, pts, mask)
        # nothing better to do: let the simulator judge (a failure counts towards giving up)
        return Decision(action, mask=mask, instance=instance, planner="local_adjustment",
                        message=f"{cls} at {dist:.2f} m (trying)")

    def _go_to_stand(self, frame, world, traversable) -> Optional[Decision]:
        """One step towards the committed standing pose; on arrival queue the turn and tilt to
        face the target, forget the pose and return the first of those (or None)."""
        st = self.stand
        plan = NAV.plan_path(traversable, world.grid.cell(frame.pose[0], frame.pose[1]),
                             world.grid.cell(st.x, st.y), world.grid, goal_radius_m=0.0)
        step = NAV.next_action(frame.pose, plan, self.profile) if plan is not None else None
        if step is not None:
            return self._move(step, self.stand_planner, plan, f"to a pose {st.distance:.2f} m from the target")
        self.stand = None
        self.pending = (LA.turn_actions(frame.pose[2], st.yaw, self.profile.base.rotation_deg)
                        + LA.horizon_actions(frame.horizon_deg, st.horizon_deg, self.profile.camera.horizon_step_deg))
        if self.pending:
            return Decision(self.pending.pop(0), planner=self.stand_planner, message="facing the target")
        return None

    def _offset(self, action) -> float:
        if not self.p.interaction_offset or action not in self.profile.interaction.deforming_actions:
            return 0.0
        return self.profile.interaction.deform_offset + self.offset_extra
