# DIC gains for the UR5 of examples/robots/ur5.urdf (example-robot-data), synthesised by
#   exo-verify search --controller dic --robot examples/robots/ur5.urdf --delta auto --out examples/gains/ur5_dic.yaml
# (the certificate search writes beside the gains is not shipped); every joint proven (exit 0) by
#   exo-verify --controller dic --gains examples/gains/ur5_dic.yaml --robot examples/robots/ur5.urdf
controller: dic
delta:
- 11.504310914201334
- 12.723995472281588
- 40.6313280826201
- 35.3151834336265
- 17.996432189232962
- 49.2596854212968
gains:
  k1:
  - 10.19225785967711
  - 10.900481100525656
  - 23.637634207328695
  - 21.528030824720204
  - 17.168444605671173
  - 26.87557419502403
  k2:
  - 10.1754016248899
  - 10.701212980337056
  - 19.122812364910683
  - 17.827973830546153
  - 10.181328469801075
  - 52.63893335685997
  k3:
  - 17.256466371302
  - 19.085993208422384
  - 60.94699212393015
  - 52.97277515043975
  - 26.994648283849443
  - 123.149213553242
robot:
  name: ur5
  file: examples/robots/ur5.urdf
  sha256: 5c05e659a70d1a9b228cc0696a33636a69c026f48a047ce0fd8ed049542e5935
  uncertainty_sha256: 3caf648ac4b6b4559c44370cd56c0ff586db8d54ce8b32ebbf835299899058ec
