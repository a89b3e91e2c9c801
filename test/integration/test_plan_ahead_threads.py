"""The planning thread (PlanAhead) beside a fast playhead and a command thread: real threads."""

import random
import threading
import time

from continuity import HANDOVER_POSITIONS, walking_planner
import numpy as np
import pytest
from saddle_planner.model import PlannedStep, StepPlanner
from saddle_planner.model.planner import Playhead
from saddle_planner.node.plan_ahead import PlanAhead


#: The command thread's speeds: mostly walking, with stops (0.0) among them.
COMMANDED_SPEEDS = [0.0, 0.6, 0.9, 1.2, 1.5, 0.6, 0.9, 1.2, 1.5]


def test_hand_over_under_concurrent_commands_keeps_continuity(subject):
    """
    Real threads: a fast playhead, the planning thread and a command thread hammering speeds.

    Segments are played in order (each starts where the one before ended), and every sample
    follows the one before within what the fastest channel can move in that time, except right
    after a tick the planner was late for (counted, never silent).
    """
    planner = walking_planner(subject)
    lock = threading.Lock()
    errors = []
    plan_ahead = PlanAhead(planner, lock, errors.append)
    playhead = Playhead()
    stop = threading.Event()
    planned_by = set()
    original = StepPlanner._next_after

    def recording(self, *args):
        planned_by.add(threading.current_thread().name)
        return original(self, *args)

    def commander():
        generator = random.Random(7)
        while not stop.is_set():
            with lock:
                planner.command(generator.choice(COMMANDED_SPEEDS), clock[0])
            time.sleep(generator.uniform(0.0, 0.004))

    clock = [0.0]
    StepPlanner._next_after = recording
    thread = threading.Thread(target=commander, name='commands')
    try:
        thread.start()
        rows, played, starved_at = [], [], set()
        for i in range(12_000):                       # 12 s of a 1 kHz stream
            t = i * 0.001
            clock[0] = t
            starved = playhead.starved
            row, _, event = playhead.sample(planner.plan, t)
            if event is not None:
                plan_ahead.notify(event)
            if playhead.starved != starved:
                starved_at.add(i)
            if not played or played[-1] is not playhead.playing:
                played.append(playhead.playing)
            rows.append(row)
            time.sleep(0.0002)                        # 5x faster than real time
    finally:
        stop.set()
        thread.join()
        plan_ahead.stop()
        StepPlanner._next_after = original
    assert not errors
    assert 'MainThread' not in planned_by and 'saddle_planner_plan' in planned_by
    # How many steps 12 s hold depends on when the stops fell; more than 8 segments (steps
    # and standing) means hand-overs went on all along.
    assert sum(isinstance(segment, PlannedStep) for segment in played) > 4
    assert len(played) > 8
    for before, after in zip(played, played[1:]):
        if isinstance(before, PlannedStep):
            assert after.start_time == pytest.approx(before.end_time)
    jumps = np.abs(np.diff(np.asarray(rows)[:, HANDOVER_POSITIONS], axis=0)).max(axis=1)
    smooth = [jump for i, jump in enumerate(jumps, start=1)
              if i not in starved_at and i - 1 not in starved_at]
    assert max(smooth) < 0.02, max(smooth)             # 1 ms at <= 6 m/s swing foot speed
    assert len(starved_at) <= 0.01 * len(rows)
