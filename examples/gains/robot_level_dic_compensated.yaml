# DIC gains for the robot-level verdict with the nominal compensation and without the disturbance of eq. 31
# (exo-verify robot --compensation --no-disturbance): found by
#   exo-verify search --controller dic --robot-level --compensation --no-disturbance --uncertainty-scale 0.1
# (the normalised set (8, 8, 2) scaled per joint; smallest peak torque among the proven candidates).
controller: dic
gains:
  k1:
  - 33.96038470801545
  - 25.277721400994075
  - 100.45559325853209
  - 51.43010478008141
  - 94.19632038680145
  k2:
  - 23.659303083805284
  - 18.959458920880635
  - 53.3645791572265
  - 32.2987380000339
  - 50.85081880633552
  k3:
  - 17.492581950354943
  - 11.23315883039251
  - 88.99307214462165
  - 32.600264887338554
  - 80.80643041483643
