"""saddle_planner: human-like walking setpoints from the saddle-space gait model."""

__version__ = '0.1.0'
