"""The hand-over between plans, pure: commands near a boundary, starts, the playhead (issue 10)."""

from continuity import HANDOVER_POSITIONS, walking_planner
import numpy as np
import pytest
from saddle_planner.model import PlannedStep, PlannerOptions, Standing, StepPlanner
from saddle_planner.model.planner import HANDOVER_MARGIN, Playhead


def test_a_command_near_the_boundary_takes_effect_one_step_later(subject):
    planner = walking_planner(subject)
    planner.sample(0.5)
    step = planner.current
    assert isinstance(step, PlannedStep)
    planned = planner.plan.upcoming
    planner.command(1.0, step.end_time - 2 * HANDOVER_MARGIN)
    replanned = planner.plan.upcoming
    assert replanned is not planned                    # in time: replanned
    planner.command(1.5, step.end_time - HANDOVER_MARGIN / 2)
    assert planner.plan.upcoming is replanned          # too close: kept
    assert planner.plan.current is step and planner.target_speed == 1.5
    planner.sample(step.end_time)
    assert planner.current is replanned                # 1.5 m/s applies one step later
    assert planner.plan.upcoming.step.after.speed > replanned.step.after.speed


def test_a_start_from_standing_begins_a_margin_after_the_command(subject):
    planner = StepPlanner(subject, PlannerOptions(handover_margin=HANDOVER_MARGIN))
    planner.sample(3.0)
    planner.command(1.0, 3.0)
    assert isinstance(planner.plan.current, Standing)
    assert planner.plan.upcoming.start_time == pytest.approx(3.0 + HANDOVER_MARGIN)
    assert planner.sample(3.0 + HANDOVER_MARGIN / 2)[1] == planner.sample(2.0)[1]   # standing


def test_the_playhead_never_swaps_the_segment_it_plays(subject):
    """A plan made before the playhead entered a segment is not followed."""
    planner = walking_planner(subject)
    planner.sample(0.1)
    step = planner.current
    old_plan = planner.plan
    playhead = Playhead()
    playhead.sample(old_plan, step.end_time - 0.01)
    row, _, event = playhead.sample(old_plan, step.end_time + 0.001)
    assert event is old_plan.upcoming                  # entered the planned-ahead step
    planner.command(0.8, step.end_time - 1.0)          # a stale replan of that step
    stale = planner.plan
    assert stale.current is step and stale.upcoming is not old_plan.upcoming
    later, _, event = playhead.sample(stale, step.end_time + 0.002)
    assert event is None and playhead.playing is old_plan.upcoming
    assert np.abs(later - row)[HANDOVER_POSITIONS].max() < 0.01   # no jump to the stale plan


def test_a_late_start_from_standing_is_planned_again_not_entered_part_way(subject):
    planner = StepPlanner(subject, PlannerOptions(handover_margin=HANDOVER_MARGIN))
    standing, _ = planner.sample(0.0)
    planner.command(1.0, 0.0)
    row, _ = planner.sample(50.0)                       # the clock jumped (simulated time)
    assert np.abs(row - standing)[HANDOVER_POSITIONS].max() == 0.0
    assert planner.plan.upcoming.start_time == pytest.approx(50.0 + HANDOVER_MARGIN)


def test_the_plan_is_immutable_and_replaced_whole(subject):
    planner = walking_planner(subject)
    plan = planner.plan
    with pytest.raises(Exception):
        plan.upcoming = None
    planner.sample(plan.current.end_time)
    assert planner.plan is not plan and planner.plan.current is plan.upcoming
