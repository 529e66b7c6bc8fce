# Ship A at full scale: the Takaoki 3 m model scaled by Froude similarity (docs/scaling.md).
# lambda = 1 / 0.021258 = 47.04, the ship-domain scale of A.yaml (0.75 m/s at model scale
# is about 10 knots at full scale), so L = 141.1 m.
name: A_full
description: Takaoki-type ship at full scale (141 m), Froude-scaled from the 3 m model A
froude_scale:
  model: A
  ratio: 47.0411
