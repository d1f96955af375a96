# Paper, Table 2: NTSMC gains kept from the paper's reference [12].
# Surface s = e1 + rho*sign(e2)|e2|^omega2, reaching -k1*s - k2*sign(s)|s|^omega1
# (see exo_verify/controllers.py for the full law). No Lyapunov check: simulation only.
controller: ntsmc
gains:
  rho: [0.5, 0.5, 0.5, 0.5, 0.5]
  k1: [1, 1, 1, 1, 1]
  k2: [0.01, 0.01, 0.01, 0.01, 0.01]
  omega1: 0.75
  omega2: 1.25
