# A transit skill (PACTS, DDPM + the MLP denoiser): push_through_<b> from the toolkit's segments
# of transit-start and whole-scene demonstrations (scripts/train_push_skills.sh). The block's
# goal frame gives the agent's position in the block's frame, which the choice of contact
# depends on. For the T as written; the L: --set skill=push_through_l and the goal frame of l
# (see align_skill.yaml).
approach: pacts
skill: push_through_t
representation:
  action: {kind: delta, reference: [agent_x, agent_y]}
  observation:
    - {kind: goal_frame, block: t, goal: [400.0, 120.0, 0.0]}  # PushBarrierLayout.goal_poses
policy:
  horizon: 16
  observation: {n_obs_steps: 2, state_hidden_dims: [256], state_feature_dim: 64}
  backbone: {kind: mlp, width: 512, n_blocks: 3}
  objective: {kind: ddpm, num_train_steps: 100, num_inference_steps: 8, sampler: ddim}
train:
  steps: 60000
  batch_size: 256
  lr: 1.0e-3
  warmup_steps: 200
  ema_decay: 0.995
  checkpoint_every: 10000
  seed: 0
