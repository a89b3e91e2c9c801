"""The saddle gait model and step planner: plain Python and numpy, no ROS."""

from .gait import (feasible_speed_range, FeasibleRange, gait_feasibility, gait_parameters,
                   GaitOptions, GaitParameters, InfeasibleGait)
from .planner import CommandResult, PlannedStep, PlannerOptions, Standing, StepPlanner
from .step import CHANNELS, PHASE_NAMES, Step
from .subject import load_subject_file, SubjectError, SubjectParameters

__all__ = [
    'CHANNELS', 'CommandResult', 'FeasibleRange', 'GaitOptions', 'GaitParameters',
    'InfeasibleGait', 'PHASE_NAMES', 'PlannedStep', 'PlannerOptions', 'Standing', 'Step',
    'StepPlanner', 'SubjectError', 'SubjectParameters', 'feasible_speed_range',
    'gait_feasibility', 'gait_parameters', 'load_subject_file',
]
