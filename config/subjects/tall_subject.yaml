# An example of a subject fitted on its own: a taller adult (h = 1.86 m) whose step width did
# not depend on speed (slope 0.0, as the paper's R^2 suggests), whose step length law was
# refitted, and whose other laws are the default's scaled to the height (dynamic similarity,
# docs/fitting.md). Body ratios are the paper's.
saddle_planner:
  ros__parameters:
    subject:
      name: "tall_subject_example"
      body_height: 1.86
      foot_cor_distance: 0.1
      pendulum_length_ratio: 0.5943
      ankle_heel_distance_ratio: 0.0253
      ankle_height_ratio: 0.039
      step_width_slope: 0.0
      step_width_intercept: 0.115
      lateral_sway_gain: 1.77
      step_length_slope: 0.93
      step_length_intercept: -0.28
      step_length_exponent: 0.3
      heel_strike_angle_slope: 0.108
      heel_strike_angle_intercept: 0.189
      stance_fraction_slope: -0.0757
      stance_fraction_intercept: 0.6945
      stance_fraction_slow_slope: -0.35
      slow_walking_speed: 0.52
      toe_off_pitch_slope: 0.292858
      toe_off_pitch_intercept: 0.551189
      swing_heel_height_ratio: 0.12
      swing_clearance: 0.015
      max_heading_change_per_step: 0.436332 # 25 deg (docs/model.md, section 8)
      min_turn_radius: 1.0                   # m (Orendurff et al. 2006)
      thigh_length_ratio: 0.245
      shank_length_ratio: 0.246
      hip_width_ratio: 0.1
      hip_drop_ratio: 0.076
      hip_flexion_min: -0.523599
      hip_flexion_max: 2.094395
      hip_abduction_min: -0.523599
      hip_abduction_max: 0.785398
      knee_flexion_min: -0.087266
      knee_flexion_max: 2.356194
      ankle_dorsiflexion_min: -0.872665
      ankle_dorsiflexion_max: 0.436332
