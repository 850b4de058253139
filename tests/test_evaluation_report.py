"""The report's target checks and tables on hand-made results (no rollouts)."""

import pytest
from pacts_core.evaluation.report import group, target_checks, write_report

H = 4


def result(label, objective="ddpm", backbone="unet", reward=(0.5, 0.1), f1=0.9,
           cons=(1.0, 0.99, 0.97, 0.96)):
    actor = label.split("+")[0]
    policy = {"approach": actor, "label": label, "objective": objective, "backbone": backbone,
              "train_steps": 10, "batch_size": 8, "beliefs": None}
    if "+" in label:
        policy["beliefs"] = {"approach": label.split("+")[1], "train_steps": 10, "batch_size": 8}
    stat = lambda m, s=0.01: {"mean": m, "se": s}  # noqa: E731
    curve = {"mean": list(cons), "se": [0.0] * H}
    summary = {"max_reward": stat(*reward), "steps_to_max_reward": stat(40.0, 2.0),
               "success": stat(0.5), "f1": stat(f1), "precision": stat(f1), "recall": stat(f1),
               "accuracy": stat(f1), "f1_per_predicate": {"mean": [f1, f1], "se": [0, 0]},
               "reached": {"mean": [1.0, 0.5], "se": [0, 0]},
               "cross_cons": curve, "cross_brier": curve, "cross_nll": curve,
               "baselines": {"constant": {"cross_cons": curve, "cross_brier": curve,
                                          "cross_nll": curve}}}
    return {"policy": policy, "summary": summary, "predicate_names": ["(a)", "(b)"],
            "per_seed": [{"steps": 50}, {"steps": 60}], "episode_seconds": 3.0,
            "config": {"num_seeds": 2, "first_seed": 0, "execute_steps": 8, "threshold": 0.5,
                       "coherence_every": 1, "branch": "copy"},
            "env": {"env_id": "Test-v0", "max_steps": 100}}


def checks_of(results):
    return {(c["setting"], c["target"]): c["met"] for c in target_checks(group(results))}


def test_targets_met_and_missed():
    checks = checks_of([
        result("pacts", reward=(0.92, 0.02), f1=0.96),
        # 0.95 vs PACTS's 0.92: the difference 0.03 is within sqrt(0.02^2 + 0.03^2) = 0.036
        result("action_only+predicate_only", reward=(0.95, 0.03), f1=0.8),
        result("multitask", f1=0.97),
        result("pacts", backbone="transformer", reward=(0.5, 0.01), f1=0.9,
               cons=(1.0, 0.94, 1.0, 1.0)),
        result("action_only+predicate_only", backbone="transformer", reward=(0.6, 0.01)),
    ])
    assert checks[("DDPM + UNet", "Max Reward >= action-only's (within one SE)")]
    assert checks[("DDPM + UNet", "Max Reward >= 0.9")]
    assert checks[("DDPM + UNet", "Macro F1 >= 0.95")]
    assert checks[("DDPM + UNet", "Macro F1 >= action-only + predicate-only's")]
    assert not checks[("DDPM + UNet", "Macro F1 >= multi-task's")]  # 0.96 < 0.97
    assert checks[("DDPM + UNet", "CrossCons(h) >= 0.95 for every h")]
    # 0.5 vs 0.6 is 0.1 apart, far beyond sqrt(2) * 0.01
    assert not checks[("DDPM + Transformer", "Max Reward >= action-only's (within one SE)")]
    assert not checks[("DDPM + Transformer", "CrossCons(h) >= 0.95 for every h")]
    assert ("DDPM + Transformer", "Max Reward >= 0.9") not in checks  # DDPM + UNet only


def test_report_orders_settings_and_rows(tmp_path):
    out = write_report([result("multitask", objective="cfm"), result("pacts", objective="cfm"),
                        result("pacts")], tmp_path / "r.md", title="T")
    text = out.read_text()
    rows = [line for line in text.splitlines() if line.startswith("| DDPM") or
            line.startswith("| CFM")][:3]
    assert rows[0].startswith("| DDPM + UNet | PACTS | 0.500 ± 0.100 | 40 ± 2 |")
    assert rows[1].startswith("| CFM + UNet | PACTS |")
    assert rows[2].startswith("| CFM + UNet | multi-task |")
    assert "min 0.960 at h = 4" in text
    assert "| DDPM + UNet | PACTS | 1.00 | 0.50 |" in text  # atoms reached


def test_two_results_for_one_row_are_refused():
    with pytest.raises(ValueError, match="two results for pacts"):
        group([result("pacts"), result("pacts")])
