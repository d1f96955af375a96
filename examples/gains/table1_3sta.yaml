# Paper, Table 1, column 3-STA (hand-tuned by the authors, not proven by them).
# delta: the paper states only "k3 > Delta" for a known bound Delta; 1.0 is a
# reference value, override it with --delta or use --delta auto.
controller: 3sta
delta: 1.0
gains:
  k1: [5.5, 10.5, 20.5, 20.1, 10.5]
  k2: [1.7, 1.7, 1.7, 5.5, 1.7]
  k3: [10.2, 10.2, 20.2, 5.2, 10.2]
