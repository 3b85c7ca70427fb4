# The second stairs column trains only the highest single steps. With stairs_focus.yaml's 10
# single-step rows (5, 7.8, 10.6, 13.3, 16.1, 18.9, 21.7, 24.4, 27.2, 30 cm, then 2 flights) the
# stairs columns of v19/v20 sat at levels 6.0-6.3 (21.7 cm) with 47 % success, so the 24.4 and
# 27.2 cm rows, where the eval's 26 cm cell lies, drew few samples (v20: 22.4 % at 26 cm, the
# paper 31.4). A floor at level 7 keeps that column on 24.4 cm and up (a demotion stops there),
# while the first stairs column keeps the whole range for the 14-22 cm cells.
terrain:
  column_min_levels: [0, 7, 0, 0, 0, 0]
