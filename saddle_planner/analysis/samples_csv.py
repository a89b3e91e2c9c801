"""`gait generate`: the step planner run offline from standing, its samples as a CSV."""

from dataclasses import dataclass

from ..model.legs import DEFAULT_JOINT_NAMES, JOINT_ANGLES, PELVIS_CENTRE
from ..model.planner import ACCEPTED, PlannerOptions
from ..model.profiles import run_profile
from ..model.step import CHANNELS, COM_YAW, PHASE_NAMES, RIGHT_YAW, SPEED

#: The pelvis centre (m) and the joint angles (rad) follow, named as the node's default joint
#: names (legs.py): both legs', then the pelvis's tilt, list and rotation.
PELVIS_COLUMNS = ('pelvis_x', 'pelvis_y', 'pelvis_z')
#: Last, the headings of the walking path at the CoM and the feet (rad; 0 walking straight).
YAWS = slice(COM_YAW, RIGHT_YAW + 1)
CSV_COLUMNS = (('t',) + CHANNELS[:SPEED] + ('phase', 'speed') + PELVIS_COLUMNS
               + DEFAULT_JOINT_NAMES + CHANNELS[YAWS])
#: Most samples `gait generate` writes in one run (about 140 MB of arrays, 230 MB of CSV).
MAX_SAMPLES = 1_000_000


@dataclass(frozen=True)
class Generated:
    """What a run wrote: samples, steps, and each command not taken as given: (t, reason)."""

    samples: int
    steps: int
    refused: tuple


def generate_csv(stream, subject, profile, rate, duration, options=PlannerOptions(),
                 progress=None) -> Generated:
    """
    Plan the (t, speed[, yaw_rate]) `profile` from standing, `duration` s at `rate` Hz, as CSV.

    The CSV has CSV_COLUMNS, in SI units, one row per sample; `progress` as run_profile's.
    """
    times, values, phase, results, planner = run_profile(subject, profile, rate, duration,
                                                         options, progress)
    write_samples(stream, times, values, phase)
    refused = tuple((t, result.reason) for t, result in results if result.status != ACCEPTED)
    return Generated(len(times), planner.step_count, refused)


def write_samples(stream, times, values, phase):
    """Write planner samples (rows with joints, legs.JOINT_ANGLES) with CSV_COLUMNS."""
    stream.write(','.join(CSV_COLUMNS) + '\n')
    for t, row, code in zip(times.tolist(), values.tolist(), phase.tolist()):
        stream.write(f'{t:.6f},' + ','.join(f'{v:.6f}' for v in row[:SPEED])
                     + f',{PHASE_NAMES[code]},{row[SPEED]:.6f},'
                     + ','.join(f'{v:.6f}' for v in row[PELVIS_CENTRE]) + ','
                     + ','.join(f'{v:.6f}' for v in row[JOINT_ANGLES]) + ','
                     + ','.join(f'{v:.6f}' for v in row[YAWS]) + '\n')
