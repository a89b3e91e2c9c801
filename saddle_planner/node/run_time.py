"""
Run-time parameter changes into a configured planner: speed limits, steps on demand, symmetry.

Each change is made under the planning lock at the plan's time read once the lock is held, as
commands are; a refused value raises ValueError naming it (the node returns it as the reason).
"""

from std_msgs.msg import Float64, String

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

    def on_demand(self, changes, log):
        """
        Apply mode and on_demand.* changes (PlannerOptions fields); log a new mode on `log`.

        The on-demand step's legs are checked outside the lock (about 0.1 s); a mode change
        while walking is refused by the planner (ValueError naming it).
        """
        if not changes:
            return
        planner = self.planner
        mode = changes.get('mode', planner.options.mode)
        speed = changes.get('on_demand_speed')
        wanted = speed if speed is not None else planner.options.on_demand_speed
        demand = (planner.on_demand_step(wanted)
                  if mode == ON_DEMAND and (speed is not None or planner.on_demand is None)
                  else None)
        with self.lock:
            saved = planner.options, planner.on_demand
            try:
                planner.set_on_demand(speed, changes.get('on_demand_queue'), demand)
                if mode != planner.options.mode:
                    now_ns, now = self.plan_time_now()
                    planner.set_mode(mode, now, demand)
                    log.publish_and_log(String(data=mode), now_ns)
            except ValueError:              # refused: the planner keeps what it had
                planner.options, planner.on_demand = saved
                raise

    def limits(self, changes, current):
        """Apply speed-limit changes over the `current` values; return the planner's notes."""
        if not changes:
            return []
        with self.lock:
            _, now = self.plan_time_now()
            return self.planner.set_limits(*limit_arguments(current, changes), now=now)

    def symmetry(self, value, log):
        """Give the planner the new value, for its next step; log it on `log` for replan."""
        if value is None:
            return
        planner = self.planner
        with self.lock:
            before = planner.plan
            now_ns, now = self.plan_time_now()
            planner.set_symmetry(value, now)
            log.publish_and_log(Float64(data=value), now_ns)
        if planner.plan is not before:
            self.on_plan_changed()
