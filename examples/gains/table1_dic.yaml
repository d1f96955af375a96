# Paper, Table 1, column DIC (hand-tuned by the authors, not proven by them).
# delta: reference value; override it with --delta or use --delta auto.
controller: dic
delta: 1.0
gains:
  k1: [25.5, 23.2, 28.5, 37.3, 23.6]
  k2: [3.2, 3.2, 20.2, 16.2, 3.2]
  k3: [2.02, 24.8, 25.3, 28.2, 14.7]
