"""
Run-time parameter changes into a configured planner: speed limits, steps on demand, symmetry.

Each change is made under the planning lock at the plan's time read once the lock is held, as
commands are; a refused value raises ValueError naming it (the node returns it as the reason).
"""

from std_msgs.msg import Float64

from .parameter_routing import limit_arguments
from ..model.planner import ON_DEMAND


class RunTimeChanges:
    """
    Changes into `planner` under `lock`.

    `plan_time_now()`: (the clock now in ns, the plan's time then, or None before any
    activation); `on_plan_changed()`: sends the trajectory.
    """

    def __init__(self, planner, lock, plan_time_now, on_plan_changed):
        self.planner, self.lock = planner, lock
        self.plan_time_now, self.on_plan_changed = plan_time_now, on_plan_changed

    def on_demand(self, changes, mode):
        """Apply on_demand.* changes (PlannerOptions fields); refuse a change of `mode`."""
        if not changes:
            return
        wanted = changes.get('mode', mode)
        if wanted != mode:
            raise ValueError(f'mode: {wanted!r}: the mode is read at configure; it changes only '
                             f'while the node is unconfigured (deactivate and clean up first)')
        speed = changes.get('on_demand_speed')
        demand = (self.planner.on_demand_step(speed)      # outside the lock: about 0.1 s
                  if speed is not None and mode == ON_DEMAND else None)
        with self.lock:
            self.planner.set_on_demand(speed, changes.get('on_demand_queue'), demand)

    def limits(self, changes, current):
        """Apply speed-limit changes over the `current` values; return the planner's notes."""
        if not changes:
            return []
        with self.lock:
            _, now = self.plan_time_now()
            return self.planner.set_limits(*limit_arguments(current, changes), now=now)

    def symmetry(self, value, log):
        """Give the planner the new value, for its next step; log it on `log` for replan."""
        planner = self.planner
        with self.lock:
            before = planner.plan
            now_ns, now = self.plan_time_now()
            planner.set_symmetry(value, now)
            log.publish_and_log(Float64(data=value), now_ns)
        if planner.plan is not before:
            self.on_plan_changed()
