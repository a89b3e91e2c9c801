# The paper's virtual subject (Tiseo et al.: the mean of 12 healthy adults, h = 1.71 m) with the
# paper's readings: its eq. 1 regressions, A_y as printed, the mirror toe-off and half-cosine
# eq. 8. Walk it to reproduce the paper's results (docs/model.md, `readings`); the laws the
# paper is silent on (toe-off pitch, swing) are the human ones.
# SI units: metres, seconds, radians. Every key is required; floats are written with a point.
saddle_planner:
  ros__parameters:
    readings: "paper"
    subject:
      name: "virtual_subject"
      body_height: 1.71                      # h (m)
      foot_cor_distance: 0.0921              # d: foot CoR to heel and to metatarsus (m)
      pendulum_length_ratio: 0.5943          # L_P0 / h
      ankle_heel_distance_ratio: 0.0253      # d_xAH / h
      ankle_height_ratio: 0.039              # d_zA / h
      step_width_slope: -0.009149            # d_SW = slope * v + intercept (m)
      step_width_intercept: 0.1072
      lateral_sway_gain: 1.0                 # A_y over the paper's law
      step_length_slope: 0.18798             # d_SL = slope * v^exponent + intercept (m)
      step_length_intercept: 0.3248
      step_length_exponent: 1.0
      heel_strike_angle_slope: -0.020280628  # theta_MaxHS = slope * v + intercept (rad)
      heel_strike_angle_intercept: 0.160535778
      stance_fraction_slope: -0.0611         # stance share of the cycle = slope * v + intercept
      stance_fraction_intercept: 0.6723
      stance_fraction_slow_slope: -0.0611    # ... with this slope below slow_walking_speed
      slow_walking_speed: 0.5                # m/s
      toe_off_pitch_slope: 0.305433          # foot pitch at toe-off (rad); 17.5 deg per m/s
      toe_off_pitch_intercept: 0.551189
      swing_heel_height_ratio: 0.12          # peak heel height in swing / h
      swing_clearance: 0.013                 # toe clearance at mid-swing (m)
      max_heading_change_per_step: 0.436332 # 25 deg (docs/model.md, section 8)
      min_turn_radius: 1.0                   # m (Orendurff et al. 2006)
      thigh_length_ratio: 0.245              # hip to knee / h (Winter 2009, Table 4.1)
      shank_length_ratio: 0.246              # knee to ankle / h (Winter 2009, Table 4.1)
      hip_width_ratio: 0.1                   # hip joint centre to hip joint centre / h
      hip_drop_ratio: 0.076                  # hip joint centres below the CoM / h
      hip_flexion_min: -0.523599             # ranges of motion (rad): -30 to 120 deg
      hip_flexion_max: 2.094395
      hip_abduction_min: -0.523599           # -30 (adduction) to 45 deg
      hip_abduction_max: 0.785398
      knee_flexion_min: -0.087266            # -5 (hyperextension) to 135 deg
      knee_flexion_max: 2.356194
      ankle_dorsiflexion_min: -0.872665      # -50 (plantarflexion) to 25 deg
      ankle_dorsiflexion_max: 0.436332
