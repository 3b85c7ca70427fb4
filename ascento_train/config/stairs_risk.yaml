# Fifth phase (on top of phase2_low_entropy + stairs_focus + stairs_explore), resumed at 7956; shipped as
# models/actors/ascento_stairs_v4 at 9296.
# The stairs columns stayed at levels 1.8-2.3 for 2200 iterations while the other columns rose.
# A lift attempt at the 13 cm frontier is a bad bet under these rewards: a fall costs the
# termination penalty (10) plus the rest of reward #1 (~7.4 of 10 for a robot that waits at the
# bottom, 0.6 m from the goal: 1/(1 + 0.6^2) = 0.74), while a success gains only ~2.6 over
# waiting. legged_gym's default termination penalty is 0; a smaller one makes attempts pay.
rewards:
  termination: -2.0
