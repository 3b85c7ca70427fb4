# Third phase of the shipped run (resumed from ascento_stairs_v2, on top of
# phase2_low_entropy.yaml). The stairs columns had stalled at single steps of 5-10 cm for 1400
# iterations while the other columns were at 94-100 %: the 10 -> 15 cm jump between two stairs
# rows is the barrier (a 10 cm step is the wheel radius and can be rolled; 15 cm cannot).
terrain:
  # 10 single-step rows instead of 6: 5, 7.8, 10.6, 13.3, 16.1, 18.9, 21.7, 24.4, 27.2, 30 cm,
  # then 2 flights. (From iteration 3091 to 3300 it was 8 rows, 5, 8.6, 12.1, 15.7, ... cm: the
  # stairs columns stayed at levels 1.2-1.6, between 8.6 and 12.1 cm.)
  stairs_single_step_rows: 10
  # Half of the envs on the two stairs columns (paper: spread evenly).
  column_env_weights: [2.0, 2.0, 1.0, 1.0, 1.0, 1.0]
task:
  # Stair mode left on over other terrain is a command a person will give; train it.
  stair_mode_on_other_terrains_fraction: 0.2
ppo:
  # By iteration 2877 the learned std of one action had collapsed to 0.004-0.006 (another to
  # 0.03): the KL of any update step was then dominated by that action and the adaptive learning
  # rate sat at rsl_rl's floor of 1e-5 (41 % of the iterations since the resume, median 1.5e-5):
  # learning had stopped, which is the stairs plateau. A floor on the sampling std fixes both.
  min_action_std: 0.15
rewards:
  # From iteration ~3550: the stairs columns still stayed below the wheel radius (levels 1.3-1.5
  # of 10 single-step rows = 7.8-10.6 cm): what rolls over is learned, a lifted wheel is not.
  # The paper's "standard shaping ... feet air time", for the wheels, on stairs tiles only: a
  # 0.3 s lift pays 100 * 0.02 * (0.3 - 0.1) = 0.4 at touchdown (a stalled second costs 1).
  wheel_air_time: 100.0
  wheel_air_time_threshold_s: 0.1
