# Overlaid last on v16's configuration (v15's nineteen overlays), resumed from
# ascento_stairs_v16's checkpoint (16400), in place of nothing: it only raises
# stair_mode_other_half.yaml's fraction.
# Why (2026-12-22): v16 drives the other terrains in 97.8 % with stair mode off but 94.9 % with
# it on (2000 trials each), under target 1's 95 %, and runs/a39 traded that cell for the 14 cm
# step after ~16500. The stairs columns always run with stair mode on, so the "on, elsewhere"
# command was trained on half the non-stairs episodes only. Three quarters of them, with the
# column shares (columns_stairs_1p5.yaml) unchanged, so the steps keep their share of the batch.
task:
  stair_mode_on_other_terrains_fraction: 0.75
