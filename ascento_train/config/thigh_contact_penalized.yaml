# legged_gym's standard contact rule (terminate_after_contacts_on = ["base"],
# penalize_contacts_on = thighs, reward "collision" at -1): the paper's "standard shaping after
# legged_gym". Until now a thigh touching anything ended the episode as a fall (-10), and at
# 22 cm nine in ten of v18's falls are thigh contacts (docs/training.md): an actor never
# survives one in training, so it never learns to recover from a thigh brushing the step edge.
# Overlay last; evaluate with `./run eval --thigh-contact-continues` as well as the protocol.
task:
  terminate_on_thigh_contact: false
rewards:
  # Per second per thigh in contact: 0.02 per 20 ms step each, a sustained drag still costs.
  thigh_contact: -1.0
