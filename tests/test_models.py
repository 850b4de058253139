"""Shapes, losses and configs of the four approaches on both backbones and objectives."""

import itertools

import pytest
import torch
from pacts_core.models.configs import (
    APPROACHES,
    CFMConfig,
    DDPMConfig,
    MlpConfig,
    ObservationConfig,
    PactsConfig,
    PolicyConfig,
    TransformerConfig,
    UnetConfig,
)
from pacts_core.models.encoders import ResNet18Encoder
from pacts_core.models.policies import make_policy

BACKBONES = [UnetConfig(down_dims=(32, 64)), TransformerConfig(n_layer=1, n_emb=32, n_head=2),
             MlpConfig(width=32, n_blocks=1, diffusion_step_embed_dim=16)]
OBJECTIVES = [DDPMConfig(num_inference_steps=4), CFMConfig(num_inference_steps=4)]


def make(approach, backbone, objective, **obs):
    config = APPROACHES[approach](
        horizon=8,
        action_dim=3,
        predicate_names=("(a)", "(b)"),
        observation=ObservationConfig(state_dim=5, n_obs_steps=2, state_hidden_dims=(32,), **obs),
        backbone=backbone,
        objective=objective,
    )
    return config, make_policy(config)


def batch(b=4):
    return {
        "state": torch.randn(b, 2, 5),
        "action": torch.rand(b, 8, 3) * 2 - 1,
        "predicates": torch.randint(0, 2, (b, 8, 2)).float(),
    }


@pytest.mark.parametrize(
    "approach,backbone,objective", list(itertools.product(APPROACHES, BACKBONES, OBJECTIVES))
)
def test_every_approach_trains_and_samples_with_the_right_shapes(approach, backbone, objective):
    torch.manual_seed(0)
    config, policy = make(approach, backbone, objective)
    loss, info = policy.compute_loss(batch())
    assert torch.isfinite(loss) and loss.item() > 0
    loss.backward()
    assert all(p.grad is not None for p in policy.parameters() if p.requires_grad)
    actions, beliefs = policy.sample(batch(3))
    if config.needs_actions:
        assert actions.shape == (3, 8, 3)
    else:
        assert actions is None
    if approach == "action_only":
        assert beliefs is None
    else:
        assert beliefs.shape == (3, 8, 2)
        assert beliefs.min() >= 0.0 and beliefs.max() <= 1.0
    assert PolicyConfig.from_dict(config.to_dict()) == config


def test_image_encoder_crops_at_random_in_training_and_centre_in_eval():
    encoder = ResNet18Encoder(image_shape=(96, 96), crop_shape=(84, 84), output_dim=16)
    images = torch.randint(0, 255, (2, 3, 3, 96, 96), dtype=torch.uint8).float()
    encoder.eval()
    crops = {tuple(encoder.crop(images).flatten()[:50].tolist()) for _ in range(3)}
    assert len(crops) == 1  # centre crop is deterministic
    encoder.train()
    torch.manual_seed(0)
    crops = {tuple(encoder.crop(images).flatten()[:50].tolist()) for _ in range(8)}
    assert len(crops) > 1
    out = encoder(torch.randint(0, 255, (2, 2, 96, 96, 3), dtype=torch.uint8))
    assert out.shape == (2, 2, 16)


def test_image_policy_trains_on_camera_and_state():
    config, policy = make(
        "pacts",
        BACKBONES[0],
        OBJECTIVES[0],
        image_shape=(96, 96),
        crop_shape=(84, 84),
        image_feature_dim=16,
    )
    data = {**batch(2), "images": torch.randint(0, 255, (2, 2, 96, 96, 3), dtype=torch.uint8)}
    loss, _ = policy.compute_loss(data)
    loss.backward()
    with pytest.raises(ValueError, match="built for images"):
        policy.sample(batch(1))


@pytest.mark.parametrize(
    "bad,match",
    [
        (dict(backbone=UnetConfig(down_dims=(32, 64, 128)), horizon=6), "divisible"),
        (dict(horizon=0), "horizon must be > 0"),
    ],
)
def test_invalid_policy_configs_are_refused(bad, match):
    with pytest.raises(ValueError, match=match):
        PactsConfig(**bad)


def test_invalid_part_configs_name_the_field():
    with pytest.raises(ValueError, match="n_groups"):
        UnetConfig(down_dims=(30,), n_groups=8)
    with pytest.raises(ValueError, match="n_head"):
        TransformerConfig(n_emb=30, n_head=4)
    with pytest.raises(ValueError, match="sampler"):
        DDPMConfig(sampler="euler")
    with pytest.raises(ValueError, match="unknown approach"):
        PolicyConfig.from_dict({"approach": "diffusion"})
    with pytest.raises(ValueError, match="action_dim is not set"):
        make_policy(
            PactsConfig(predicate_names=("(a)",), observation=ObservationConfig(state_dim=2))
        )


def test_sampling_is_deterministic_given_a_generator_and_varies_without():
    _, policy = make("pacts", BACKBONES[0], OBJECTIVES[0])
    policy.eval()
    state = {"state": torch.zeros(2, 2, 5)}
    one = policy.sample(state, torch.Generator().manual_seed(3))
    two = policy.sample(state, torch.Generator().manual_seed(3))
    other = policy.sample(state, torch.Generator().manual_seed(4))
    assert torch.equal(one[0], two[0]) and torch.equal(one[1], two[1])
    assert not torch.equal(one[0], other[0])


@pytest.mark.parametrize("approach", list(APPROACHES))
def test_rows_marked_as_padding_get_no_loss(approach):
    _, policy = make(approach, BACKBONES[0], OBJECTIVES[0])
    b = batch()
    b["action_is_pad"] = torch.zeros(4, 8, dtype=torch.bool)
    b["action_is_pad"][1, 5:] = True  # sample 1's last 3 rows are another skill's actions
    b["predicates_is_pad"] = torch.zeros(4, 8, dtype=torch.bool)
    b["predicates_is_pad"][2, 6:] = True  # sample 2 cannot foresee its last 2 rows
    kept = torch.ones(4, 8, 5, dtype=torch.bool)  # [actions | predicates]
    kept[1, 5:, :3] = False
    kept[2, 6:, 3:] = False
    if policy.has_actions:
        channels = 5 if approach == "pacts" else 3
        errors = torch.rand(4, 8, channels)  # stands in for the objective's per-element errors
        errors[~kept[..., :channels]] = 1e6
        policy.objective.loss = lambda net, y0, cond: errors.clone()
        loss, info = policy.compute_loss(b)
        assert info["action_loss"] == pytest.approx(errors[..., :3][kept[..., :3]].mean().item())
        if approach == "pacts":
            assert loss.item() == pytest.approx(errors[kept].mean().item(), rel=1e-6)
            assert info["predicate_loss"] == pytest.approx(errors[..., 3:][kept[..., 3:]].mean())
    if approach in ("predicate_only", "multitask"):  # a BCE head: the masked targets flipped
        flipped = {**b, "predicates": torch.where(b["predicates_is_pad"][..., None],
                                                  1.0 - b["predicates"], b["predicates"])}
        torch.manual_seed(0)
        first = policy.compute_loss(b)[1]["predicate_loss"]
        torch.manual_seed(0)
        assert policy.compute_loss(flipped)[1]["predicate_loss"] == pytest.approx(first)
        del flipped["predicates_is_pad"]
        torch.manual_seed(0)
        assert policy.compute_loss(flipped)[1]["predicate_loss"] != pytest.approx(first)
    del b["action_is_pad"], b["predicates_is_pad"]
    if policy.has_actions:
        assert policy.compute_loss(b)[1]["action_loss"] > 1e4  # unmarked, those rows count


@pytest.mark.parametrize("sampler", ["ddim", "ddpm"])
def test_a_sample_predicting_ddpm_denoises_to_what_its_network_predicts(sampler):
    from pacts_core.models.objectives import DDPMObjective

    clean = torch.linspace(-0.8, 0.8, 8 * 3).reshape(1, 8, 3)
    def oracle(y, steps, cond):  # a perfect clean-sample predictor for a one-point data set
        return clean.expand_as(y)

    cond = torch.zeros(2, 4)
    sample = DDPMObjective(num_inference_steps=8, sampler=sampler, prediction_type="sample")
    assert torch.allclose(sample.sample(oracle, cond, (2, 8, 3), torch.Generator().manual_seed(0)),
                          clean.expand(2, 8, 3), atol=1e-4)
    assert sample.loss(oracle, clean.expand(2, 8, 3), cond).abs().max() == 0
    # The same network read as a noise predictor does not land on it.
    epsilon = DDPMObjective(num_inference_steps=8, sampler=sampler)
    assert not torch.allclose(
        epsilon.sample(oracle, cond, (2, 8, 3), torch.Generator().manual_seed(0)),
        clean.expand(2, 8, 3), atol=1e-2)
    with pytest.raises(ValueError, match="prediction_type must be 'epsilon' or 'sample'"):
        DDPMConfig(prediction_type="v_prediction")


@pytest.mark.parametrize("backbone", BACKBONES)
def test_beliefs_that_follow_actions_see_the_actions_and_the_actions_not_them(backbone):
    """PactsConfig(beliefs_follow_actions=True): the action channels' output is that of a
    backbone over the actions alone; the belief channels' output moves with the actions."""
    torch.manual_seed(0)
    config = PactsConfig(
        horizon=8, action_dim=3, predicate_names=("(a)", "(b)"),
        observation=ObservationConfig(state_dim=5, n_obs_steps=2, state_hidden_dims=(32,)),
        backbone=backbone, objective=DDPMConfig(num_inference_steps=4),
        beliefs_follow_actions=True,
    )
    policy = make_policy(config)
    net, cond, t = policy.backbone, policy.encode(batch(2)), torch.tensor([5, 5])
    y = torch.randn(2, 8, 5)
    other_beliefs = torch.cat([y[..., :3], torch.randn(2, 8, 2)], dim=-1)
    other_actions = torch.cat([torch.randn(2, 8, 3), y[..., 3:]], dim=-1)
    with torch.no_grad():
        out = net(y, t, cond)
        out_b, out_a = net(other_beliefs, t, cond), net(other_actions, t, cond)
    assert torch.equal(out[..., :3], out_b[..., :3])  # actions never see the beliefs
    assert not torch.allclose(out[..., 3:], out_a[..., 3:])  # beliefs follow the actions
    loss, _ = policy.compute_loss(batch())
    loss.backward()
    assert all(p.grad is not None for p in policy.parameters() if p.requires_grad)
    actions, beliefs = policy.sample(batch(3))
    assert actions.shape == (3, 8, 3) and beliefs.shape == (3, 8, 2)
    assert PolicyConfig.from_dict(config.to_dict()) == config
    with pytest.raises(ValueError, match="beliefs_follow_actions must be true or false"):
        PactsConfig(beliefs_follow_actions="yes")


@pytest.mark.parametrize("backbone", BACKBONES)
def test_a_belief_encoder_keeps_the_belief_loss_out_of_the_actions_features(backbone):
    """PactsConfig(belief_encoder=True): the belief channels' output sends no gradient into
    the actions' encoder, and the action channels' none into the beliefs' encoder."""
    torch.manual_seed(0)
    config = PactsConfig(
        horizon=8, action_dim=3, predicate_names=("(a)", "(b)"),
        observation=ObservationConfig(state_dim=5, n_obs_steps=2, state_hidden_dims=(32,)),
        backbone=backbone, objective=DDPMConfig(num_inference_steps=4),
        beliefs_follow_actions=True, belief_encoder=True,
    )
    policy = make_policy(config)
    out = policy.backbone(torch.randn(2, 8, 5), torch.tensor([5, 5]), policy.encode(batch(2)))
    out[..., 3:].sum().backward(retain_graph=True)
    assert all(p.grad is None or not p.grad.any() for p in policy.encoder.parameters())
    assert any(p.grad is not None and p.grad.any() for p in policy.belief_encoder.parameters())
    policy.zero_grad(set_to_none=True)
    out[..., :3].sum().backward()
    assert all(p.grad is None or not p.grad.any() for p in policy.belief_encoder.parameters())
    actions, beliefs = policy.sample(batch(3))
    assert actions.shape == (3, 8, 3) and beliefs.shape == (3, 8, 2)
    assert PolicyConfig.from_dict(config.to_dict()) == config
    with pytest.raises(ValueError, match="belief_encoder needs beliefs_follow_actions"):
        PactsConfig(belief_encoder=True)
