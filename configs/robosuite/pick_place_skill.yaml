# One robosuite PickPlace skill (PACTS, flow matching + UNet); dataset/output/skill are set per skill:
#   pacts train --config configs/robosuite/pick_place_skill.yaml \
#     --set dataset=skills/pick_place_milk output=runs/pick_place_milk skill=pick_place_milk
# The cube-packing recipe (configs/cube_packing/pack_skill.yaml) on the Panda's 5-d action, but
# CFM: the DDPM (epsilon) version left the gripper command and grasp beliefs unlearned
# (scripts/channel_loss.py; models/robosuite_pick_place/MODEL_CARD.md).
approach: pacts
policy:
  horizon: 16
  observation: {n_obs_steps: 2, state_hidden_dims: [256], state_feature_dim: 64}
  backbone: {kind: unet, down_dims: [32, 64, 128], kernel_size: 5, n_groups: 8}
  objective: {kind: cfm, num_inference_steps: 10}
train:
  steps: 8000
  batch_size: 128
  lr: 1.0e-3
  warmup_steps: 200
  ema_decay: 0.995
  checkpoint_every: 500
  seed: 0
