# DIC gains for the Panda of examples/robots/panda.urdf (example-robot-data), synthesised by
#   exo-verify search --controller dic --robot examples/robots/panda.urdf --delta auto --out examples/gains/panda_dic.yaml
# (the certificate search writes beside the gains is not shipped); every joint proven (exit 0) by
#   exo-verify --controller dic --gains examples/gains/panda_dic.yaml --robot examples/robots/panda.urdf
controller: dic
delta:
- 66.58046302774875
- 40.28888822367541
- 87.60884477928057
- 81.56964871610595
- 114.09535357590204
- 51.593543323566
- 109.35252196628073
gains:
  k1:
  - 32.854475351343474
  - 23.504635339978467
  - 39.451358695797154
  - 75.23369393844872
  - 94.09617368616752
  - 34.64736773087874
  - 45.73505418939912
  k2:
  - 24.479055685416842
  - 19.042058555027047
  - 28.079878970777727
  - 67.73693778346464
  - 80.11156994245269
  - 26.93574210946576
  - 31.371526862690736
  k3:
  - 99.87069454162312
  - 60.433332335513114
  - 131.41326716892087
  - 122.35447307415892
  - 171.14303036385306
  - 77.39031498534901
  - 164.0287829494211
robot:
  name: panda
  file: examples/robots/panda.urdf
  sha256: 994f1fa95ca57a2762a7aa45b66d7eae480c09bfe02f3d3867b1e7169ecd45fc
  uncertainty_sha256: 354047d3281bb7bf56fb47795cbef909dbb7b1ba168b20d457eadcc0e9379ad3
  frozen:
    panda_finger_joint1: 0.04
    panda_finger_joint2: 0.04
