"""One trial's gait measures, whichever file they came from: the rows `gait fit` fits."""

from dataclasses import dataclass


@dataclass(frozen=True)
class SideMeasures:
    """One side's means in a marker trial (events.analyse): what the per-side keys fit."""

    step_length: float          # the steps that land this foot (m)
    stance_fraction: float      # of this foot's strides
    stance_time: float          # heel strike to toe-off (s)
    heel_strike_angle: float    # toe up (rad)
    toe_clearance: float        # toe marker's lowest in mid-swing above its flat height (m)


@dataclass(frozen=True)
class Measurement:
    """
    One trial's means (SI units, radians, stance as a fraction of the gait cycle).

    The speed and the four measures of the regressions come from every source; the rest is
    None where the source does not give it: a parameter CSV has no cadence, foot length,
    strides or events (and may lack the stance share), a marker trial no `trial` name.
    """

    path: str
    speed: float
    step_length: float
    step_width: float
    heel_strike_angle: float
    stance_fraction: object = None  # float, or None where not measured
    trial: str = ''                 # the CSV's trial column (or its row)
    cadence: object = None          # steps per minute
    foot_length: object = None      # heel marker to toe marker, flat foot (m)
    strides: object = None          # complete strides found
    steps: object = None            # steps found
    events: object = None           # 'left_strike' etc. -> times (s)
    filled: object = None           # marker -> frames filled
    sides: object = None            # 'left' / 'right' -> SideMeasures (marker trials)

    def as_dict(self):
        """Return the row of `gait fit --json` (`trials`)."""
        return {'path': self.path, 'speed': self.speed, 'step_length': self.step_length,
                'step_width': self.step_width, 'heel_strike_angle': self.heel_strike_angle,
                'stance_fraction': self.stance_fraction, 'cadence': self.cadence,
                'strides': self.strides, 'events': self.events, 'filled_frames': self.filled,
                'sides': None if self.sides is None else {
                    side: vars(measures) for side, measures in self.sides.items()}}
