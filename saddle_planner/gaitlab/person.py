"""
`gait fit` in one call: a person's trial files, each read by its type, to a subject and a report.

A `.csv` holds per-trial parameters (parameters_csv.py), any other file is a marker trial
(markers.py, then events.py); both give Measurements, which fit.py fits. Without trials the
default subject is scaled to the height. The notes say, for each measured speed the fitted
subject cannot walk, which limit of the model stops it.
"""

from dataclasses import dataclass

from .events import analyse, parse_marker_option
from .fit import fit_subject, scale_to_height, subject_yaml, symmetry_indices
from .markers import GaitLabError, read_markers
from .parameters_csv import read_parameters
from ..model.feasibility import feasible_speed_range, FeasibleRange, gait_feasibility
from ..model.gait import GaitOptions, InfeasibleGait
from ..model.subject import SubjectParameters


def read_trials(paths, markers=None, belt_speed=None, height=None):
    """
    Return the Measurements of trial files: every row of a `.csv`, one per marker trial.

    `markers` is the `--markers ROLE=NAME,...` text (parsed before any file is read);
    `belt_speed` and `height` go to events.analyse.
    """
    chosen = parse_marker_option(markers)
    measured = []
    for path in paths:
        if str(path).lower().endswith('.csv'):
            measured.extend(read_parameters(path))
        else:
            measured.append(analyse(read_markers(path), chosen, belt_speed, height))
    return measured


@dataclass(frozen=True)
class PersonFit:
    """A fitted subject with its regressions, notes, trials and feasible speeds."""

    subject: SubjectParameters
    regressions: dict       # name -> fit.Regression
    notes: list
    trials: list            # Measurements
    feasible: FeasibleRange
    sources: tuple          # the trial files as given

    def subject_file(self):
        """Return the subject file's text (fit.subject_yaml: the fit quality as comments)."""
        return subject_yaml(self.subject, self.regressions, self.notes, self.sources)

    def as_dict(self):
        """Return `gait fit --json`'s report (but its `out` and `plots`)."""
        return {'subject': self.subject.as_dict(),
                'regressions': {k: vars(r) for k, r in self.regressions.items()},
                'trials': [trial.as_dict() for trial in self.trials], 'notes': self.notes,
                'symmetry': symmetry_indices(self.trials, self.subject),
                'feasible_speed_range': [self.feasible.low, self.feasible.high]}


def fit_person(paths, height, name=None, options=GaitOptions(), markers=None,
               belt_speed=None) -> PersonFit:
    """
    Fit a subject of body `height` (m) to the trial files `paths` (none: scale the default).

    `name` defaults to `fitted_subject` (`height_scaled_subject` without trials); `options`
    judge the feasible speeds; `markers` and `belt_speed` as read_trials. GaitLabError if the
    fitted subject has no feasible speed.
    """
    measured = read_trials(paths, markers, belt_speed, height)
    name = name or ('fitted_subject' if measured else 'height_scaled_subject')
    if measured:
        subject, regressions, notes = fit_subject(measured, height, name)
    else:
        subject = SubjectParameters(**dict(scale_to_height(height).as_dict(), name=name))
        regressions, notes = {}, [f'no trials: the default subject scaled to h = {height} m '
                                  f'by dynamic similarity']
    try:
        feasible = feasible_speed_range(subject, options)
    except InfeasibleGait as error:
        raise GaitLabError(f'the fitted subject has no feasible speed: {error}') from None
    for trial in measured:
        if not feasible.low <= trial.speed <= feasible.high:
            notes.append(f'{trial.path}: the person walked {trial.speed:.2f} m/s, outside the '
                         f'feasible {feasible.low:.2f}-{feasible.high:.2f} m/s: '
                         f'{gait_feasibility(subject, trial.speed, options)}')
    return PersonFit(subject, regressions, notes, measured, feasible, tuple(paths))
