# DIC gains for the robot-level verdict (exo-verify robot): the normalised set (8, 8, 2) scaled per joint by
# the exact law to L_j with L = 2 (I - 2 k3n |B_off|)^-1 r (r, |B_off|: rigorous bounds along the tracking
# trajectory with a tenth of the robot file's uncertainty block; exo_verify.synthesis.robot_search), rounded up.
controller: dic
gains:
  k1: [396.2, 309.3, 1196.3, 605.1, 957.5]
  k2: [149.4, 124.1, 342.1, 205.2, 289.5]
  k3: [696.9, 480.7, 3656.9, 1315.5, 2618.7]
