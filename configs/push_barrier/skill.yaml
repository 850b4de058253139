# One PushBarrier skill (PACTS, DDPM + UNet) for the composed stack; dataset/output/skill are
# set per skill (scripts/train_push_skills.sh):
#   pacts train --config configs/push_barrier/skill.yaml \
#     --set dataset=skills/align_t output=runs/align_t skill=align_t
approach: pacts
policy:
  horizon: 16
  observation: {n_obs_steps: 2, state_hidden_dims: [256], state_feature_dim: 64}
  backbone: {kind: unet, down_dims: [32, 64, 128], kernel_size: 5, n_groups: 8}
  objective: {kind: ddpm, num_train_steps: 100, num_inference_steps: 8, sampler: ddim}
train:
  steps: 6000
  batch_size: 128
  lr: 1.0e-3
  warmup_steps: 200
  ema_decay: 0.995
  checkpoint_every: 1000
  seed: 0
