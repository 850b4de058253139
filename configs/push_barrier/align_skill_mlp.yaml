# An alignment skill (PACTS, DDPM + the MLP denoiser) for the state-feedback expert's
# demonstrations from through starts (`pacts record-demos --env push_barrier --recorder-arg
# start=through`). The MLP trains about 4x faster than the UNet on CPU (docs/models.md).
# Delta actions and the block's goal frame (pacts_core/data/transforms.py). For the T as
# written; the L: --set skill=align_l and the goal frame of l (see align_skill.yaml).
# beliefs_follow_actions: the actions are denoised apart from the beliefs (0-2 of 40 starts
# aligned without it, 10 with it); belief_encoder: the beliefs read the observation through
# an encoder of their own (19 of 40, as action-only's 20; models/push_barrier/MODEL_CARD.md).
# The shipped align_t and align_l: 20 000 steps on 2000 `through` + 300 whole-scene
# demonstrations, run executing 2 actions.
approach: pacts
skill: align_t
representation:
  action: {kind: delta, reference: [agent_x, agent_y]}
  observation:
    - {kind: goal_frame, block: t, goal: [400.0, 120.0, 0.0]}  # PushBarrierLayout.goal_poses
policy:
  horizon: 16
  beliefs_follow_actions: true
  belief_encoder: true
  observation: {n_obs_steps: 2, state_hidden_dims: [256], state_feature_dim: 64}
  backbone: {kind: mlp, width: 512, n_blocks: 3}
  objective: {kind: ddpm, num_train_steps: 100, num_inference_steps: 8, sampler: ddim}
train:
  steps: 20000
  batch_size: 256
  lr: 1.0e-3
  warmup_steps: 200
  ema_decay: 0.995
  checkpoint_every: 1000
  seed: 0
