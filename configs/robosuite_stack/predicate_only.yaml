# The predicate-only baseline p(z | o) on robosuite Stack demonstrations (state observations):
# the same observation encoder and a BCE head over the belief trajectory. It has no
# backbone or objective to vary, so scripts/policy_table.sh robosuite_stack trains it once and pairs
# it with every setting's action-only generator.
approach: predicate_only
skill: stack
predicate_key: observation.oracle_predicates  # the oracle labels the demonstrations as recorded
policy:
  horizon: 16
  observation: {n_obs_steps: 2, state_hidden_dims: [128], state_feature_dim: 64}
  head_hidden_dims: [256, 256]
train: {steps: 3000, batch_size: 128, lr: 1.0e-3, warmup_steps: 50, ema_decay: 0.995,
        checkpoint_every: 100000, seed: 0}
