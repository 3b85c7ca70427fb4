# Fourth phase (on top of phase2_low_entropy.yaml + stairs_focus.yaml), resumed at iteration 6720.
# Iterations 5746-6720 left the stairs columns at levels 2.0-2.1 (10.6 cm rolls or grips over the
# riser; 13.3 cm needs a lifted wheel), with every action's std sitting on the 0.15 floor: the
# optimizer keeps narrowing the distribution, so a lift that is not yet paid for is rarely tried.
# A higher floor keeps sampling it.
ppo:
  min_action_std: 0.22
