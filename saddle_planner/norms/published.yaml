# Normative human walking: the reference `gait compare` sets the planner against.
#
# Each quantity has one or more series, each from one source. A point gives the human mean and
# the band [low, high] at one walking speed (m/s); between the points of a series the band is
# interpolated linearly in speed, outside them the series says nothing (a one-point series holds
# within 0.05 m/s of its speed, a series marked `any_speed` at every speed). A series
# `from: gait_lab` takes its points from gait_lab.yaml (generated from real trials).
#
# `set_by` says what in the planner fixes the quantity: `model` (the model's readings, which
# the human-likeness targets cover), `subject` (the subject's own regressions: step length,
# width, heel-strike pitch) or `cadence` (the model's shape and the subject's step time
# together). `scale: height` means the values are fractions of body height.
sources:
  schreiber2019: >-
    Schreiber C, Moissenet F (2019). A multimodal dataset of human gait at different walking
    speeds established on injury-free adult participants. Sci Data 6:111,
    doi:10.1038/s41597-019-0124-4 (CC BY 4.0). Four overground trials of two adults (1.76 and
    1.77 m) at self-selected (about 1.24 m/s) and fast (about 1.71 m/s) speed, measured here by
    scripts/gait_lab_norms.py (gait_lab.yaml); band mean +- 2 SD over 4 strides per speed.
  fukuchi2018: >-
    Fukuchi CA, Fukuchi RK, Duarte M (2018). A public dataset of overground and treadmill
    walking kinematics and kinetics in healthy individuals. PeerJ 6:e4640,
    doi:10.7717/peerj.4640; data figshare doi:10.6084/m9.figshare.5722711 (CC BY 4.0). Values
    as read from its per-trial files in this project's human-likeness survey (issue 7); means
    are approximate and the bands are the survey's spread, not re-derived in this repository.
  orendurff2004: >-
    Orendurff MS, Segal AD, Klute GK, Berge JS, Rohr ES, Kadel NJ (2004). The effect of walking
    speed on center of mass displacement. J Rehabil Res Dev 41(6A):829-834. Means at the
    slowest (0.7 m/s) and fastest (1.6 m/s) speeds of its abstract; bands +- 1 cm vertical and
    +- 2 cm mediolateral (about 2 SD), approximate.
  moosabhoy2006: >-
    Moosabhoy MA, Gard SA (2006). Methodology for determining the sensitivity of swing leg toe
    clearance and leg length to swing leg joint angles during gait. Gait Posture 24(4):493-501,
    doi:10.1016/j.gaitpost.2005.12.004. Minimum toe clearance 1.9 +- 0.5 cm at about 51 % of
    swing, 10 adults at self-selected speed; band mean +- 2 SD.

  smith2018: >-
    Smith AJJ, Lemaire ED (2018). Temporal-spatial gait parameter models of very slow walking.
    Gait Posture 61:125-129, doi:10.1016/j.gaitpost.2018.01.003: 30 healthy adults on a
    self-paced treadmill at 0.2-0.8 m/s; step length and step frequency linear in speed, stride,
    stance and double-support times bending upward below an inflection at 0.5 m/s. The
    per-speed means and SDs at 0.4, 0.6 and 0.8 m/s are those of the first author's thesis
    (Table 8-1) as quoted in a secondary digest; they were not checked against the primary
    here. Cadence band mean +- 2 SD; stance and double-support shares from the mean stride time
    and the stance time +- 1 SD (the thesis gives SDs of times, not of shares).
  smith2018_slow_extrapolated: >-
    This package's extrapolation of smith2018 to 0.2 m/s (a speed that study measured, whose
    values were not at hand): step length along the linear law that study reports (0.24 + 0.35
    v m through its 0.4-0.8 m/s means), stance share along its 0.4-0.6 m/s slope, with wide
    bands. A placeholder for the measured values, to be replaced by them.
  kirtley1985: >-
    Kirtley C, Whittle MW, Jefferson RJ (1985). Influence of walking speed on gait parameters.
    J Biomed Eng 7(4):282-288: stance share of the cycle = 64.2 - 3.5 v (% , v in m/s, r =
    0.71), as given on the first author's teaching site; band +- 4 points (about 2 SD of the
    62 +- 1.9-2.5 % reported for normal adults there).

quantities:
  stance_pct:
    label: stance
    unit: '% of cycle'
    set_by: subject
    series:
      - source: smith2018_slow_extrapolated
        points:
          - {speed: 0.2, mean: 75.4, low: 70.4, high: 80.4}
      - source: smith2018
        points:
          - {speed: 0.4, mean: 71.9, low: 67.2, high: 76.6}
          - {speed: 0.6, mean: 68.4, low: 61.8, high: 75.0}
          - {speed: 0.8, mean: 65.9, low: 60.6, high: 71.2}
      - source: kirtley1985
        points:
          - {speed: 0.6, mean: 62.1, low: 58.1, high: 66.1}
          - {speed: 1.0, mean: 60.7, low: 56.7, high: 64.7}
          - {speed: 1.4, mean: 59.3, low: 55.3, high: 63.3}
      - source: fukuchi2018
        points:
          - {speed: 0.7, mean: 62.0, low: 59.0, high: 65.0}
      - from: gait_lab
  double_support_pct:
    label: double support
    unit: '% of cycle'
    set_by: subject
    series:
      - source: smith2018_slow_extrapolated
        points:
          - {speed: 0.2, mean: 50.8, low: 40.8, high: 60.8}
      - source: smith2018
        points:
          - {speed: 0.4, mean: 43.2, low: 34.2, high: 52.2}
          - {speed: 0.6, mean: 35.5, low: 23.5, high: 47.5}
          - {speed: 0.8, mean: 31.1, low: 20.5, high: 41.7}
      - source: fukuchi2018
        points:
          - {speed: 0.7, mean: 24.0, low: 18.0, high: 30.0}
      - from: gait_lab
  swing_time:
    label: swing duration
    unit: s
    set_by: cadence
    series:
      - source: smith2018
        points:
          - {speed: 0.4, mean: 0.54, low: 0.44, high: 0.64}
          - {speed: 0.6, mean: 0.48, low: 0.36, high: 0.60}
          - {speed: 0.8, mean: 0.45, low: 0.37, high: 0.53}
      - source: fukuchi2018
        points:
          - {speed: 0.7, mean: 0.53, low: 0.47, high: 0.59}
          - {speed: 1.2, mean: 0.44, low: 0.40, high: 0.48}
      - from: gait_lab
  cadence:
    label: cadence
    unit: steps/min
    set_by: subject
    series:
      - source: smith2018_slow_extrapolated
        points:
          - {speed: 0.2, mean: 38.7, low: 24.3, high: 53.1}
      - source: smith2018
        points:
          - {speed: 0.4, mean: 64.8, low: 50.4, high: 79.2}
          - {speed: 0.6, mean: 80.4, low: 66.0, high: 94.8}
          - {speed: 0.8, mean: 91.8, low: 78.6, high: 105.0}
      - from: gait_lab
  step_length:
    label: step length
    unit: m
    set_by: subject
    scale: height
    series:
      - from: gait_lab
  com_z_ptp:
    label: CoM vertical peak-to-peak
    unit: m
    set_by: model
    series:
      - source: orendurff2004
        points:
          - {speed: 0.7, mean: 0.027, low: 0.017, high: 0.037}
          - {speed: 1.6, mean: 0.048, low: 0.038, high: 0.058}
  com_y_ptp:
    label: CoM mediolateral peak-to-peak
    unit: m
    set_by: subject
    series:
      - source: orendurff2004
        points:
          - {speed: 0.7, mean: 0.070, low: 0.050, high: 0.090}
          - {speed: 1.6, mean: 0.038, low: 0.018, high: 0.058}
  toe_off_pitch:
    label: foot pitch at toe-off (heel up)
    unit: deg
    set_by: model
    series:
      - source: fukuchi2018
        points:
          - {speed: 0.9, mean: 48.0, low: 38.0, high: 58.0}
          - {speed: 1.3, mean: 53.0, low: 43.0, high: 63.0}
          - {speed: 1.7, mean: 62.0, low: 52.0, high: 72.0}
      - from: gait_lab
  peak_pitch:
    label: peak foot pitch in early swing
    unit: deg
    set_by: model
    series:
      - from: gait_lab
  heel_strike_pitch:
    label: foot pitch at heel strike (toe up)
    unit: deg
    set_by: subject
    series:
      - from: gait_lab
  heel_height:
    label: peak heel height in swing
    unit: m
    set_by: model
    scale: height
    series:
      - from: gait_lab
  toe_clearance:
    label: toe clearance, mid-swing minimum
    unit: m
    set_by: model
    series:
      - from: gait_lab
      - source: moosabhoy2006
        any_speed: true
        points:
          - {speed: 1.3, mean: 0.019, low: 0.009, high: 0.029}
  com_az_min:
    label: peak downward CoM acceleration
    unit: m/s^2
    set_by: cadence
    series:
      - source: fukuchi2018
        points:
          - {speed: 1.3, mean: -2.6, low: -3.6, high: -1.6}
          - {speed: 1.6, mean: -3.7, low: -4.7, high: -2.7}
      - from: gait_lab
  com_az_max:
    label: peak upward CoM acceleration
    unit: m/s^2
    set_by: cadence
    series:
      - source: fukuchi2018
        points:
          - {speed: 1.6, mean: 4.1, low: 3.1, high: 5.1}
      - from: gait_lab
  com_acc_shape:
    label: CoM accel. x t_Step^2 / peak-to-peak
    unit: '1'
    set_by: model
    series:
      - from: gait_lab
  pelvis_vx_ptp:
    label: pelvis forward speed peak-to-peak
    unit: m/s
    set_by: model
    series:
      - from: gait_lab
  knee_swing_peak:
    label: knee flexion peak in swing
    unit: deg
    set_by: model
    series:
      - from: gait_lab
  knee_loading_peak:
    label: knee flexion peak, loading response
    unit: deg
    set_by: model
    series:
      - from: gait_lab
  hip_extension_peak:
    label: hip extension peak, late stance (flexion min)
    unit: deg
    set_by: model
    series:
      - from: gait_lab
  ankle_push_off_peak:
    label: ankle plantarflexion peak at toe-off (dorsi min)
    unit: deg
    set_by: model
    series:
      - from: gait_lab

curves:
  pitch_curve:
    label: foot pitch over the gait cycle (heel up +)
    x: '% of gait cycle from heel strike'
    unit: deg
  heel_curve:
    label: heel height through swing
    x: '% of swing from toe-off'
    unit: m
    scale: height
  toe_curve:
    label: toe (2nd metatarsal head) height through swing
    x: '% of swing from toe-off'
    unit: m
  path_curve:
    label: foot centre height against forward travel in swing
    x: '% of the forward travel from toe-off to heel strike'
    unit: m
    scale: height
  com_acc_curve:
    label: vertical CoM acceleration over the gait cycle
    x: '% of gait cycle from heel strike'
    unit: m/s^2
  hip_curve:
    label: hip flexion (thigh from vertical, pelvis level) over the gait cycle
    x: '% of gait cycle from heel strike'
    unit: deg
  knee_curve:
    label: knee flexion over the gait cycle
    x: '% of gait cycle from heel strike'
    unit: deg
  ankle_curve:
    label: ankle dorsiflexion over the gait cycle
    x: '% of gait cycle from heel strike'
    unit: deg
  list_curve:
    label: pelvic list over the gait cycle (this leg's side up +, about its mean)
    x: '% of gait cycle from heel strike'
    unit: deg
