"""
Where a run-time parameter change goes: the planner, the diagnostics window or Settings.

Pure, no rclpy. Which parameters may change is `Spec.read_only` alone (rclpy refuses the others
first); a change is checked against its Spec before anything is applied, and then goes to the
planner's speed limits (`SPEED_LIMITS`), the diagnostics options (`diagnostics.*`) or the
Settings field of its name, which every user reads afresh; the on-demand ones (`ON_DEMAND`)
to the planner (StepPlanner.set_on_demand) and its options in Settings.
"""

from dataclasses import dataclass, field, replace

from ..settings import check_value, SPEC_BY_NAME

#: Run-time parameters the planner itself applies (StepPlanner.set_limits).
SPEED_LIMITS = ('min_speed', 'max_speed', 'max_speed_change_per_step')
#: The run-time parameter the planner takes for its per-side gait (StepPlanner.set_symmetry).
SYMMETRY = 'symmetry'
DIAGNOSTICS = 'diagnostics.'
#: Run-time parameters of steps on demand: {name: PlannerOptions field}. `mode` only while
#: unconfigured (the node refuses it otherwise).
ON_DEMAND = {'mode': 'mode', 'on_demand.speed': 'on_demand_speed',
             'on_demand.queue': 'on_demand_queue'}


@dataclass
class Routed:
    """One set of parameter changes, by where each goes: {name: value} each."""

    limits: dict = field(default_factory=dict)        # SPEED_LIMITS
    diagnostics: dict = field(default_factory=dict)   # DiagnosticsOptions fields
    settings: dict = field(default_factory=dict)      # Settings fields
    on_demand: dict = field(default_factory=dict)     # ON_DEMAND's PlannerOptions fields
    symmetry: float = None                            # SYMMETRY's new value, if changed


def route(changes):
    """
    Return the Routed of (name, value) changes; raise ValueError 'name: problem' for a bad one.

    Names without a Spec, and read-only ones, are left out (rclpy has refused those).
    """
    routed = Routed()
    for name, value in changes:
        spec = SPEC_BY_NAME.get(name)
        if spec is None or spec.read_only:
            continue
        problem = check_value(spec, value)
        if problem:
            raise ValueError(f'{name}: {problem}')
        if name in SPEED_LIMITS:
            routed.limits[name] = value
        elif name in ON_DEMAND:
            routed.on_demand[ON_DEMAND[name]] = value
        elif name == SYMMETRY:
            routed.symmetry = value
        elif name.startswith(DIAGNOSTICS):
            routed.diagnostics[name[len(DIAGNOSTICS):]] = value
        else:
            routed.settings[name] = value
    return routed


def limit_arguments(current, limits):
    """
    Return StepPlanner.set_limits' (min_speed, max_speed, max_speed_change_per_step).

    `current`: every SPEED_LIMITS parameter's value now; `limits`: the changed ones. A speed
    limit of 0 means none (None).
    """
    merged = {**{name: current[name] for name in SPEED_LIMITS}, **limits}
    return (merged['min_speed'] or None, merged['max_speed'] or None,
            merged['max_speed_change_per_step'])


def updated_settings(settings, routed):
    """Return `settings` with the routed diagnostics and Settings changes (itself if none)."""
    changes = dict(routed.settings)
    if routed.diagnostics:
        changes['diagnostics'] = replace(settings.diagnostics, **routed.diagnostics)
    if routed.on_demand:
        changes['planner'] = replace(settings.planner, **routed.on_demand)
    return replace(settings, **changes) if changes else settings
