# Second phase of the shipped run (resumed at iteration ~1000): a smaller entropy bonus, so
# that the learned action std shrinks where precision at the goal matters (it had grown from
# 0.43 to 0.8 under entropy_coef 0.005 while the 20 cm success radius needs precise stops).
ppo:
  entropy_coef: 0.001
