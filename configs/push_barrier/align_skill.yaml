# An alignment skill (PACTS, DDPM + UNet) trained on alignment demonstrations from through starts
# (`pacts record-demos --env push_barrier --recorder-arg start=through`): the block is past the
# gap, the skill pushes it onto its goal. Delta actions and the block's goal frame
# (pacts_core/data/transforms.py). For the T as written; the L:
#   pacts train --config configs/push_barrier/align_skill.yaml \
#     --set dataset=skills/align_l output=runs/align_l skill=align_l \
#     --set 'representation={action: {kind: delta, reference: [agent_x, agent_y]},
#            observation: [{kind: goal_frame, block: l, goal: [400.0, 400.0, 0.0]}]}'
approach: pacts
skill: align_t
representation:
  action: {kind: delta, reference: [agent_x, agent_y]}
  observation:
    - {kind: goal_frame, block: t, goal: [400.0, 120.0, 0.0]}  # PushBarrierLayout.goal_poses
policy:
  horizon: 16
  observation: {n_obs_steps: 2, state_hidden_dims: [256], state_feature_dim: 64}
  backbone: {kind: unet, down_dims: [64, 128, 256], kernel_size: 5, n_groups: 8}
  objective: {kind: ddpm, num_train_steps: 100, num_inference_steps: 8, sampler: ddim}
train:
  steps: 30000
  batch_size: 128
  lr: 1.0e-3
  warmup_steps: 200
  ema_decay: 0.995
  checkpoint_every: 1000
  seed: 0
