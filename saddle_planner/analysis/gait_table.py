"""`gait table`: a subject's steady gait per speed, one row each, and the feasible speeds."""

from dataclasses import dataclass

from ..model.feasibility import feasible_speed_range, FeasibleRange, gait_feasibility
from ..model.gait import gait_parameters, GaitOptions, InfeasibleGait

#: The values of a row after its `speed` (the `gait table --json` keys but `feasible`, `reason`).
COLUMNS = ('t_step', 'cadence', 'step_length', 'step_width', 'a_y', 'a_z', 't_hs0', 'z_max',
           'double_support_pct', 'stance_pct')


@dataclass(frozen=True)
class GaitTable:
    """The rows of `gait table`, and the feasible speeds (None where not asked for)."""

    rows: list
    feasible: FeasibleRange = None


def table_row(subject, speed, options=GaitOptions()):
    """
    Return the row of one speed: `speed`, COLUMNS, `feasible` and `reason`.

    Where the model has no gait at all the COLUMNS are None; a gait that exists but is not
    physical (feasibility.py) keeps its values, with the reason.
    """
    row = {'speed': speed}
    try:
        gait = gait_parameters(subject, speed, options)
    except InfeasibleGait as error:
        row.update(dict.fromkeys(COLUMNS))
        row.update(feasible=False, reason=str(error))
        return row
    reason = gait_feasibility(subject, speed, options)
    row.update(t_step=gait.step_time, cadence=gait.cadence, step_length=gait.step_length,
               step_width=gait.step_width, a_y=gait.a_y, a_z=gait.a_z, t_hs0=gait.t_hs0,
               z_max=gait.z_max, double_support_pct=100.0 * gait.double_support_fraction,
               stance_pct=100.0 * gait.stance_fraction, feasible=reason is None,
               reason=reason or '')
    return row


def gait_table(subject, speeds, options=GaitOptions(), with_range=True) -> GaitTable:
    """
    Return the row of each speed and, `with_range`, the subject's feasible speeds.

    The range raises InfeasibleGait for a subject with no feasible speed at all; the rows alone
    (`gait table --json`) are made for any subject.
    """
    rows = [table_row(subject, speed, options) for speed in speeds]
    return GaitTable(rows, feasible_speed_range(subject, options) if with_range else None)
