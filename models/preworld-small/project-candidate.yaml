# occloop run ... --model preworld:models/preworld-small/preworld-small.ckpt --planner-config THIS
# The model's trajectory projected onto the safety gate's kinematic limits
# before the gate checks it (planner/trajectory_projection.h); everything
# else at its default (docs/planner-config.md). MODEL_CARD.md, "Kinematic
# projection", gives what it changes; not the default (chosen on the
# validation suite by driving score).
gate:
  project_candidate: true
