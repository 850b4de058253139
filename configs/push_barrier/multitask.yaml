# The multi-task baseline on PushBarrier demonstrations (state observations): a shared
# encoder, the PACTS generator for actions and a BCE head for the belief trajectory, losses
# summed. `dataset` and `output` are set by scripts/push_barrier_table.sh, which also swaps
# backbone and objective per setting.
approach: multitask
skill: push_barrier
policy:
  horizon: 16
  observation: {n_obs_steps: 2, state_hidden_dims: [128], state_feature_dim: 64}
  backbone: {kind: unet, down_dims: [32, 64, 128], kernel_size: 5, n_groups: 8,
             diffusion_step_embed_dim: 64}
  objective: {kind: ddpm, num_train_steps: 100, num_inference_steps: 8}
  head_hidden_dims: [256, 256]
  predicate_loss_weight: 1.0
train: {steps: 1000, batch_size: 64, lr: 1.0e-3, warmup_steps: 50, ema_decay: 0.995,
        checkpoint_every: 100000, seed: 0}
