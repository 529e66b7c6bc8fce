# Ship B at full scale: the Esso Osaka 3 m model scaled by Froude similarity to the
# 325 m tanker (L_pp 325 m; docs/ship_model.md, "Ship domain"), lambda = 325 / 3.
name: B_full
description: Esso Osaka tanker at full scale (325 m), Froude-scaled from the 3 m model B
froude_scale:
  model: B
  ratio: 108.33333333333333
