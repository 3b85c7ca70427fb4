# Overlay beyond the paper (with phase2_low_entropy + stairs_focus + stairs_explore + stairs_risk):
# a second position reward with a narrow kernel, exp(-(d / 0.25 m)^2) over reward #1's window.
# Why: with reward #1 alone, a robot that waits 0.6 m in front of a step earns 7.4 of the best 10,
# so a climb gains ~2.6 and risks a fall; the v4 actor ends most 14 cm trials there (median
# final distance 0.59 m). With this term the same wait earns ~0 of another 10, a climb to within
# 10 cm ~8.5. It applies on every tile (success everywhere is "within 20 cm").
rewards:
  position_precise: 10.0
  position_precise_sigma_m: 0.25
