"""The paper's central claim on a bimodal task: jointly sampled actions and beliefs agree.

At the start state the observation does not tell left from right, so the sampled action mode
decides which predicate becomes true. PACTS samples [x | z] in one draw and so pairs them; the
multi-task baseline's BCE head is independent of the sampled actions and lands near chance.
Coherence is averaged over the two action modes, so a head that always names one goal gets 0.5.
Measured here (400 steps, batch 64; 200 samples), see the module docstring of the test below.
"""

import numpy as np
import pytest
from pacts_core.data.synthetic import balanced_coherence, induced_mode
from pacts_core.inference import SkillPolicy
from policy_fixtures import bimodal_source, tiny_trainer

START = np.zeros((200, 2, 2), dtype=np.float32)  # 200 samples from the ambiguous start state


def coherence_after_training(tmp_path, approach, backbone, objective):
    trainer = tiny_trainer(
        tmp_path / approach,
        source=bimodal_source(200),
        approach=approach,
        backbone=backbone,
        objective=objective,
        steps=400,
        batch_size=64,
    )
    trainer.fit()
    policy = SkillPolicy(
        trainer.ema.module,
        trainer.normalizers["state"],
        trainer.normalizers["action"],
        trainer.metadata,
    )
    actions, beliefs = policy.sample(START, seed=0)
    return balanced_coherence(actions, beliefs), induced_mode(actions).mean()


@pytest.mark.slow
@pytest.mark.parametrize("objective", ["ddpm", "cfm"])
@pytest.mark.parametrize("backbone", ["unet", "transformer", "mlp"])
def test_pacts_pairs_actions_and_beliefs_far_more_often_than_multitask(
    tmp_path, backbone, objective
):
    pacts, pacts_right = coherence_after_training(tmp_path, "pacts", backbone, objective)
    multitask, _ = coherence_after_training(tmp_path, "multitask", backbone, objective)
    print(f"coherence {backbone} {objective}: pacts {pacts:.3f} multitask {multitask:.3f}")
    assert 0.2 < pacts_right < 0.8, "PACTS collapsed to one mode; coherence would be trivial"
    assert pacts >= 0.8, f"PACTS coherence {pacts:.2f}"
    # An action-independent head scores 0.5 by construction; 0.65 leaves room for sampling noise.
    assert multitask <= 0.65, f"multi-task coherence {multitask:.2f}"
    assert pacts - multitask >= 0.25, (pacts, multitask)
