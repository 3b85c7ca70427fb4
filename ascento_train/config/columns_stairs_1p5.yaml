# Applied after stairs_focus.yaml, in place of columns_equal.yaml: the two stairs columns get
# 1.5 times the share of each other column (stairs_focus: 2, columns_equal: 1), and the run
# keeps the rest of stairs_focus.
# Resumes of the scratch line's 8800 (docs/training.md): at 2:1 (runs/a9) the steps were
# climbed more but other terrains with stair mode off fell to 80-87 %; at 1:1 (runs/a11) they
# held at 92.3-92.7 % (two snapshots measured) but the 14 cm climbs fell from 55.7 to 26-55 %
# and the stairs columns' training level slid from 3.2 to 2.6-3.0. This is the share between
# them.
terrain:
  column_env_weights: [1.5, 1.5, 1.0, 1.0, 1.0, 1.0]
