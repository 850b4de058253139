"""Every evaluation metric against values worked out by hand (in the comments)."""

import math

import numpy as np
import pytest
from pacts_core.evaluation.metrics import (
    NLL_EPS,
    base_rate_beliefs,
    base_rates,
    coherence_curves,
    constant_beliefs,
    mean_se,
    predicate_scores,
    reward_scores,
)

# Beliefs and oracle of 4 decision points x 3 atoms. Thresholded (>= 0.5):
#   atom 0 predicted T T F F, oracle T F F T: tp 1, fp 1, fn 1 -> P 1/2, R 1/2, F1 2/4
#   atom 1 predicted F T F T, oracle F T F T: tp 2           -> P 1,   R 1,   F1 1
#   atom 2 predicted T F F F (0.5 reads true), oracle never:  tp 0, fp 1 -> P 0, R 0/0 = 1, F1 0
BELIEFS = np.array([[0.9, 0.2, 0.5], [0.6, 0.7, 0.1], [0.1, 0.4, 0.0], [0.3, 0.8, 0.2]])
ORACLE = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 0], [1, 1, 0]], dtype=bool)


def test_predicate_scores_macro_average_by_hand():
    s = predicate_scores(BELIEFS, ORACLE)
    assert s.f1_per_predicate == pytest.approx((0.5, 1.0, 0.0))
    assert s.f1 == pytest.approx(0.5)  # (0.5 + 1 + 0) / 3
    assert s.precision == pytest.approx(0.5)  # (0.5 + 1 + 0) / 3
    assert s.recall == pytest.approx(2.5 / 3)  # (0.5 + 1 + 1) / 3
    assert s.accuracy == pytest.approx(9 / 12)  # 2 + 4 + 3 of 12 cells right


def test_an_atom_never_true_nor_predicted_scores_one():
    s = predicate_scores(np.array([[0.1], [0.4]]), np.array([[False], [False]]))
    assert (s.f1, s.precision, s.recall, s.accuracy) == (1.0, 1.0, 1.0, 1.0)


def test_threshold_moves_the_decision():
    # At 0.75 atom 0 predicts T F F F: tp 1, fp 0, fn 1 -> F1 2/3; atom 1 F F F T: F1 2/3;
    # atom 2 nothing predicted, nothing true -> 1.
    s = predicate_scores(BELIEFS, ORACLE, threshold=0.75)
    assert s.f1_per_predicate == pytest.approx((2 / 3, 2 / 3, 1.0))


# Two chunks, H = 2, one atom.
#   h = 1: (0.8 vs 1) right, (0.6 vs 0) wrong -> Cons 0.5; Brier (0.04 + 0.36) / 2 = 0.2;
#          NLL (-ln 0.8 - ln 0.4) / 2
#   h = 2: (0.3 vs 1) wrong, (0.9 vs 1) right -> Cons 0.5; Brier (0.49 + 0.01) / 2 = 0.25;
#          NLL (-ln 0.3 - ln 0.9) / 2
CHUNK_BELIEFS = np.array([[[0.8], [0.3]], [[0.6], [0.9]]])
CHUNK_ORACLE = np.array([[[1], [1]], [[0], [1]]], dtype=bool)


def test_coherence_curves_by_hand():
    c = coherence_curves(CHUNK_BELIEFS, CHUNK_ORACLE)
    assert c.cons.tolist() == [0.5, 0.5]
    assert c.brier == pytest.approx([0.2, 0.25])
    assert c.nll == pytest.approx([-(math.log(0.8) + math.log(0.4)) / 2,
                                   -(math.log(0.3) + math.log(0.9)) / 2])


def test_constant_and_base_rate_baselines_by_hand():
    constant = coherence_curves(constant_beliefs(CHUNK_ORACLE.shape), CHUNK_ORACLE)
    assert constant.cons.tolist() == [0.5, 1.0]  # 0.5 reads true: right wherever the atom holds
    assert constant.brier == pytest.approx([0.25, 0.25])
    assert constant.nll == pytest.approx([math.log(2), math.log(2)])
    prior = coherence_curves(base_rate_beliefs(np.array([0.75]), CHUNK_ORACLE.shape),
                             CHUNK_ORACLE)
    assert prior.brier == pytest.approx([(0.25**2 + 0.75**2) / 2, 0.25**2])
    assert prior.nll == pytest.approx([-(math.log(0.75) + math.log(0.25)) / 2, -math.log(0.75)])


def test_nll_of_a_confident_miss_is_clipped():
    c = coherence_curves(np.zeros((1, 1, 1)), np.ones((1, 1, 1), dtype=bool))
    assert c.nll[0] == pytest.approx(-math.log(NLL_EPS))  # ~13.8, finite


def test_base_rates_are_label_frequencies():
    labels = np.array([[1, 0], [1, 1], [0, 0], [1, 0]], dtype=np.float32)
    assert base_rates(labels).tolist() == [0.75, 0.25]


def test_reward_scores_take_the_first_step_at_the_maximum():
    assert reward_scores(np.array([0.1, 0.5, 0.3, 0.5, 0.2])) == (0.5, 2)
    assert reward_scores(np.array([0.0])) == (0.0, 1)


def test_mean_and_standard_error():
    mean, se = mean_se([1.0, 2.0, 3.0, 4.0])
    assert mean == 2.5
    assert se == pytest.approx(math.sqrt(5 / 3) / 2)  # sample std sqrt(5/3), n = 4
    curve_mean, curve_se = mean_se([[0.0, 1.0], [2.0, 1.0]])
    assert curve_mean.tolist() == [1.0, 1.0] and curve_se.tolist() == pytest.approx([1.0, 0.0])
    single_mean, single_se = mean_se([0.7])
    assert single_mean == 0.7 and math.isnan(single_se)


def test_bad_inputs_are_named():
    with pytest.raises(ValueError, match="same 2-d shape"):
        predicate_scores(BELIEFS, ORACLE[:2])
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        predicate_scores(BELIEFS * 2, ORACLE)
    with pytest.raises(ValueError, match="same 3-d shape"):
        coherence_curves(BELIEFS, ORACLE)
    with pytest.raises(ValueError, match="do not match 2 predicates"):
        base_rate_beliefs(np.array([0.5]), (3, 4, 2))
    with pytest.raises(ValueError, match="non-empty 1-d"):
        reward_scores(np.array([]))
