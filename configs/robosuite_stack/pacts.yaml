# PACTS on robosuite Stack demonstrations (state observations): one generative model of
# y = [actions | predicate beliefs]. `dataset` and `output` are set by
# scripts/policy_table.sh robosuite_stack, which also swaps backbone and objective per setting:
#   pacts train --config configs/robosuite_stack/pacts.yaml --set dataset=DEMOS output=RUN
approach: pacts
skill: stack
predicate_key: observation.oracle_predicates  # the oracle labels the demonstrations as recorded
policy:
  horizon: 16
  observation: {n_obs_steps: 2, state_hidden_dims: [128], state_feature_dim: 64}
  backbone: {kind: unet, down_dims: [32, 64, 128], kernel_size: 5, n_groups: 8,
             diffusion_step_embed_dim: 64}
  objective: {kind: ddpm, num_train_steps: 100, num_inference_steps: 8}
train: {steps: 3000, batch_size: 128, lr: 1.0e-3, warmup_steps: 50, ema_decay: 0.995,
        checkpoint_every: 100000, seed: 0}
