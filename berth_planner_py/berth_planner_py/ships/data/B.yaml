# Ship B: Esso Osaka 3 m model (VLCC hull, one propeller, one conventional rudder).
# Coefficients as published by Osaka Univ. (Maki lab), system-identified model
# (Miyauchi et al. 2022, JMST 27:1065):
#   NAOE-5thLab/mmg-1p1r-simulator pyshipsim/obj_ship_mmg/mmg_esso_3m/f2py/
#     mmg_esso_osaka_verctor_input.f90, inputfile/MMG_params_EssoOsaka3m.csv,
#     principal_particulars_EssoOsaka3m.csv.
# Formulas and coefficient sources: docs/ship_model.md (repository root).
name: B
description: Esso Osaka 3 m model ship (single rudder, fixed-pitch propeller; underactuated)
principal:
  L: 3.0
  B: 0.48925
  d: 0.20114
  m_nd: 0.27078
  xG_nd: 0.03119
  rho: 998.0
added_mass:
  mx_nd: 0.0467
  my_nd: 0.2579
  IJ_nd: 0.0286
hull:
  X0F: -0.02139
  X0A: -0.03189
  Xvr: -0.0081
  Yv: -0.3728
  Yr: 0.116
  Nv: -0.1458
  Nr: -0.04849
  CD: 0.9665
  CrY: 2.217
  CrN: 0.8097
propeller:
  model: esso
  D: 0.084
  pitch_ratio: 0.7151
  xP_nd: -0.517
  tP: 0.22
  wP0: 0.614
  tau: 0.871
  CP_nd: -0.359
  KT: [0.3278, -0.3223, -0.156]
  # 2nd quadrant (n >= 0, u < 0; Seiun-maru fit) and n < 0 (Hachii fit): A1..A8, B1..B8
  A: [-7.90e-5, 7.99e-3, -4.93e-3, -5.87e-3, -5.58e-4, 5.08e-3, 1.702e-3, 9.16e-4]
  B: [3.50e-5, -3.17e-3, 1.96e-3, 2.33e-3, 2.25e-4, -2.16e-3, 6.27e-5, 6.25e-5]
  C3: -0.251
  C6: -0.175
  C7: 0.330
  C10: -0.233
rudder:
  model: single    # Yoshimura low-speed form with Fujii lift slope
                   # (docs/ship_model.md, "Rudders")
  A_R: 0.01063
  aspect: 1.539
  x_R: -1.5        # m
  t_R: 0.19
  a_H: 0.393
  xH_nd: -0.45
  lR_nd: -1.08
  k_x: 0.288
  epsilon: 1.42
  gamma_P: 0.3506
  gamma_N: 0.4406
  k_xrev: 0.144
  C_PR: -0.176
wind:
  rho_air: 1.220
  A_T: 0.13544
  A_L: 0.52038
  A_OD: 0.1423
  C: -0.01299
  C_BR: -0.06209
  H_BR: 0.294
  H_C: 0.10359
  B_W: 0.48925
actuators:        # pyshipsim defaults (docs/ship_model.md, "Actuators")
  delta: {unit: deg, range: [-35.0, 35.0], rate: 20.0, lag: 0.1}
  n_prop: {unit: rps, range: [-20.0, 20.0], rate: 20.0, lag: 0.1}
saturation:
  default: paper
  profiles:
    paper:          # 43 % rudder (+-15.05 deg), 50 % propeller (+-10 rps)
      delta: [0.43, 0.43]
      n_prop: [0.5, 0.5]
    full:           # the hardware ranges of "actuators": +-35 deg, +-20 rps
      delta: [1.0, 1.0]
      n_prop: [1.0, 1.0]
domain:
  lambda: 0.0092308   # 3 / 325 (Esso Osaka full scale L_pp = 325 m)
  W: 7.5
