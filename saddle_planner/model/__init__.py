"""
The saddle gait model and step planner: plain Python and numpy, no ROS, no files but a profile.

Modules import only the ones before them in LAYERS (test/unit/package/test_layers.py checks it,
function bodies included): the input error type, the reference human gait (data), a subject's
laws, one steady gait per speed, one step between two gaits, a step on demand from rest to
rest, steady strides, the legs under them, a step's rows laid onto a turning path, which speeds
are feasible, the planner, a speed profile.
"""

from .errors import InputError
from .feasibility import feasible_speed_range, FeasibleRange, gait_feasibility
from .gait import gait_parameters, GaitOptions, GaitParameters, InfeasibleGait
from .planner import CommandResult, PlannedStep, PlannerOptions, Standing, StepPlanner
from .step import CHANNELS, PHASE_NAMES, Step
from .subject import SubjectError, SubjectParameters

#: The layer order, lowest first (errors and frames are leaves: the input error type every
#: layer raises, and a helper of the node's messages).
LAYERS = ('errors', 'frames', 'reference_gait', 'subject', 'gait', 'step', 'on_demand',
          'stride', 'legs', 'turning', 'feasibility', 'planner', 'profiles')

__all__ = [
    'CHANNELS', 'CommandResult', 'FeasibleRange', 'GaitOptions', 'GaitParameters',
    'InfeasibleGait', 'InputError', 'LAYERS', 'PHASE_NAMES', 'PlannedStep', 'PlannerOptions',
    'Standing', 'Step', 'StepPlanner', 'SubjectError', 'SubjectParameters',
    'feasible_speed_range', 'gait_feasibility', 'gait_parameters',
]
