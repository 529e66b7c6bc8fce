# Ship A: Takaoki 3 m model (cement-carrier hull, fixed-pitch propeller, VecTwin rudder pair,
# bow thruster). Coefficients as published by Osaka Univ. (Maki lab):
#   fuekiyuta-19/hard_ware general_python/datalist/input_CSV_VR/
#     principal_particulars_cement.csv, MMG_params_cement.csv (commit 59e02b1);
#   model form: Fortran module Takaoki_VR_vector_input (MMG_LowSpeed_VR_model).
# Formulas and coefficient sources: docs/ship_model.md (repository root). Angles in the file are
# in the unit named by each actuator's `unit`; model coefficients use radians.
name: A
description: Takaoki 3 m model ship (VecTwin rudders, fixed-pitch propeller, bow thruster)
principal:
  L: 3.0            # m, length between perpendiculars
  B: 0.4843         # m
  d: 0.1721         # m, draft
  m_nd: 0.158065626 # m / (0.5 rho L^2 d); implies 122.2 kg (verify on the real model;
                    # docs/ship_model.md, "Data caveats")
  xG_nd: 0.03119    # x_G / L (copied from Esso Osaka in the published CSV;
                    # docs/ship_model.md, "Data caveats")
  rho: 998.0        # kg/m^3, fresh water
added_mass:
  mx_nd: 0.013809336
  my_nd: 0.200863073
  IJ_nd: 0.031384856   # (I_zG + J_z) / (0.5 rho L^4 d)
hull:                  # Yoshimura et al. 2009 unified low-speed form
                       # (docs/ship_model.md, "Hull forces")
  X0F: -0.022745466
  X0A: -0.021264937
  Xvr: -0.05182033
  Yv: -0.2089
  Yr: -0.0786
  Nv: -0.110037824
  Nr: -0.045647266
  CD: 0.823378366
  CrY: 2.15914
  CrN: 0.99643
propeller:
  model: takaoki
  D: 0.1001
  pitch_ratio: 0.6835
  xP_nd: -0.498
  wake: [0.652, -0.112, 0.0]            # 1 - w_P0 = a0 + a1 J_s + a2 J_s^2
  wake_sway: [2.227, 0.006, -0.85]      # b0, b1, b2
  thrust_deduction: [0.972, -1.04, 0.845]      # 1 - t_P0 = c(J)
  thrust_deduction_sway: [0.776, -0.024, 1.558] # d0, d1, d2
  KT: [0.2794, -0.1279, -0.285]         # J >= 0
  KT_2nd: [0.2869, 0.2109, 0.4338]      # J < 0
  sP_sign: -1.0   # s_P = v' + sP_sign * x'_P r'; the published code subtracts
                  # (docs/ship_model.md, "Propeller")
rudder:
  model: vectwin   # Kang et al. 2008 style, lab regressions (docs/ship_model.md, "Rudders")
  A_R: 0.0079662   # m^2, one blade
  aspect: 1.307692308
  x_R: -1.5694     # m
  k_x: 0.6
  e: [0.06, 0.0, 0.0]
  f: [0.016, 1.69, -1.179]
  f_clip: [0.016, 0.60556]
  g: [-0.159, -1.065, 1.01]
  g_clip: [-0.4344, -0.159]   # clip as written (the published Fortran has a bug here;
                              # docs/ship_model.md, "Rudders")
  wake_S: [0.665, 0.19, 0.051, -0.095]
  wake_P: [0.665, -0.19, 0.051, 0.095]
  neutral_S: [0.015, -0.164]
  neutral_P: [-0.008, 0.114]
  ds: [0.088, -0.11, 0.162]
  dp: [0.14, 0.0, 0.0]
  es: [0.129, -0.259, 0.343]
  ep: [-0.18, 0.085, -0.226]
  gs: [1.791, -1.861, 1.348]
  gp: [1.0, 0.0, 0.0]
  hs: [-2.489, 5.243, -4.159]
  hp: [0.343, -0.151, 0.657]
  ks: [1.399, -3.239, 2.598]
  kp: [0.011, 0.176, 0.38]
  R_S: [0.615, -1.068, -7.823, 11.07, 2.66, -3.611, 2.971, -2.602,
        -0.864, 2.719, 15.43, -44.18, 2.781, -3.55, -3.787, 4.834]
  R_P: [6.256, -12.3, 8.759, -18.38, 10.07, -30.62, 13.36, -43.29,
        6.559, -13.77, -8.238, 20.25, 9.064, -24.76, -4.256, 25.31]
  C_S: [0.0, 0.2, 0.6, 0.4]
  C_P: [0.4, 0.6, 0.2, 0.0]
  CN_slope: 2.6252           # C_N = slope * sin(alpha) for |alpha| <= CN_switch
  CN_switch: 0.6545          # rad (37.5 deg)
  CN_quad: [0.6387, 2.0621, -0.8449]   # above: sgn(a) (q0 + q1 |a| + q2 a^2)
bow_thruster:
  D: 0.039
  x: 1.3564
  K_pos: 0.16684
  K_neg: -0.2213
  aY: [0.2352, -12.701, 67.116]
  aN: [0.2231, -6.5716, 79.614]
  u_max: 0.651    # m/s, no bow-thruster force above this surge speed
wind:             # Fujiwara et al. 1998 geometry; SUBSTITUTE: Esso Osaka copy
                  # (docs/ship_model.md, "Wind")
  rho_air: 1.220
  A_T: 0.13544
  A_L: 0.52038
  A_OD: 0.1423
  C: -0.01299
  C_BR: -0.06209
  H_BR: 0.294
  H_C: 0.10359
  B_W: 0.48925
actuators:        # physical ranges and rates: pyshipsim defaults and Takaoki logs
                  # (docs/ship_model.md, "Actuators")
  delta_port: {unit: deg, range: [-105.0, 35.0], rate: 20.0, lag: 0.1}
  delta_stbd: {unit: deg, range: [-35.0, 105.0], rate: 20.0, lag: 0.1}
  n_prop: {unit: rps, range: [0.0, 20.0], rate: 20.0, lag: 0.1, fixed: 10.0}
  n_bt: {unit: rps, range: [-27.0, 27.0], rate: 20.0, lag: 0.1}
saturation:
  # Fractions of each end of the physical range that the planner may use (paper: 43 % rudder,
  # 50 % propeller, 75 % bow thruster). "braking" (default) applies 43 % to the inboard
  # (steering) side of each VecTwin blade but 85 % (89.25 deg) to the outboard side, so that
  # the blades can pass the hover angle (77.9 deg at 10 rps) and brake; "literal" applies 43 %
  # to both sides (blade limits 15.05 / 45.15 deg), under which ship A cannot brake.
  # "paper" is another name of "braking"; "full" is the hardware ranges of "actuators".
  default: braking
  profiles:
    paper: braking
    full:
      delta_port: [1.0, 1.0]
      delta_stbd: [1.0, 1.0]
      n_prop: [1.0, 1.0]
      n_bt: [1.0, 1.0]
    braking:
      delta_port: [0.85, 0.43]
      delta_stbd: [0.43, 0.85]
      n_prop: [0.5, 0.5]
      n_bt: [0.75, 0.75]
    literal:
      delta_port: [0.43, 0.43]
      delta_stbd: [0.43, 0.43]
      n_prop: [0.5, 0.5]
      n_bt: [0.75, 0.75]
domain:
  # Scale lambda from the paper's "0.75 m/s corresponds to about 10 knots full scale":
  # sqrt(lambda) = 0.75 / (10 * 0.5144) -> lambda = 1/47.0 (docs/ship_model.md, "Ship domain").
  lambda: 0.021258
  W: 7.5          # m, minimum passage width: east slip of Inukai pond (substitute;
                  # docs/ship_model.md, "Ship domain")
