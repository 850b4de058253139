"""`pacts eval run` / `pacts eval report` end to end with tiny policies trained on one demo."""

import json

import numpy as np
import pytest
import sim_bridge.envs  # noqa: F401  (registers the ids; plain `import sim_bridge` from the repo root finds the folder)
from pacts_core.cli import main
from pacts_core.data.lerobot import LeRobotDataset
from pacts_core.evaluation.config import EnvSpec, EvalConfig
from pacts_core.evaluation.policy import PolicySpec
from pacts_core.evaluation.results import episode_metrics
from pacts_core.evaluation.rollout import rollout
from pacts_core.training.config import RunConfig, TrainConfig
from pacts_core.training.run import trainer_from_run
from sim_bridge.experts.push_barrier import record_push_barrier

MAX_STEPS = 24
TINY = {
    "horizon": 16,
    "observation": {"n_obs_steps": 2, "state_hidden_dims": [32], "state_feature_dim": 16},
    "backbone": {"kind": "transformer", "n_layer": 1, "n_head": 2, "n_emb": 32},
    "objective": {"kind": "cfm", "num_inference_steps": 2},
}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("eval")
    demos = record_push_barrier(root / "demos", episodes=1, seed=0, camera=False)
    for approach in ("pacts", "action_only", "predicate_only"):
        policy = {**TINY, "head_hidden_dims": [32]} if approach == "predicate_only" else TINY
        run = RunConfig(dataset=str(demos), output=str(root / approach), approach=approach,
                        policy=policy,
                        train=TrainConfig(steps=30, batch_size=32, lr=3e-3, warmup_steps=5,
                                          checkpoint_every=1000))
        trainer_from_run(run).fit()
    return root


def eval_run(runs, out, *extra):
    return main(["eval", "run", "--checkpoint", str(runs / "pacts" / "last"),
                 "--env-module", "sim_bridge.envs", "--max-steps", str(MAX_STEPS),
                 "--seeds", "2", "--workers", "2", "--compile", "none", "--out", str(out),
                 *extra])


@pytest.fixture(scope="module")
def pacts_result(runs):
    out = runs / "results" / "pacts.json"
    assert eval_run(runs, out) == 0
    return json.loads(out.read_text())


def test_parallel_rollouts_match_an_in_process_rollout(runs, pacts_result):
    result = pacts_result
    rows = result["per_seed"]
    assert [r["seed"] for r in rows] == [10_000, 10_001]
    assert all(r["steps"] == MAX_STEPS and r["decisions"] == MAX_STEPS // 8 for r in rows)
    assert len(result["summary"]["cross_cons"]["mean"]) == 16
    # base rates are the training labels' frequencies
    labels = LeRobotDataset(runs / "demos").episode(0)["observation.predicates"]
    assert result["base_rates"] == pytest.approx((labels > 0.5).mean(axis=0).tolist())
    # a worker process computes exactly what the same rollout computes here
    policy = PolicySpec(checkpoint=str(runs / "pacts" / "last"), compile=None)()
    env = EnvSpec(env_id="PACTS/PushBarrier-v0", max_steps=MAX_STEPS)
    record = rollout(policy, env, EvalConfig(), seed=10_001)
    here = episode_metrics(record, np.array(result["base_rates"]), 0.5)
    for key in ("max_reward", "steps_to_max_reward", "f1", "accuracy", "cross_cons", "cross_nll"):
        assert rows[1][key] == pytest.approx(here[key]), key
    for name in ("constant", "base_rate"):
        for key, curve in here["baselines"][name].items():
            assert rows[1]["baselines"][name][key] == pytest.approx(curve), (name, key)


def test_pair_and_report(runs, pacts_result):
    results = runs / "results"
    code = main(["eval", "run", "--row", "pair", str(runs / "action_only" / "last"),
                 str(runs / "predicate_only" / "last"), "--out-dir", str(results),
                 "--env-module", "sim_bridge.envs", "--max-steps", str(MAX_STEPS), "--seeds", "2",
                 "--workers", "0"])
    assert code == 0
    pair = json.loads((results / "pair.json").read_text())
    assert pair["policy"]["label"] == "action_only+predicate_only"
    assert pair["policy"]["beliefs"]["approach"] == "predicate_only"
    report = runs / "report" / "table.md"
    notes = runs / "notes.md"
    notes.write_text("## Why\n\nA one-demo, 30-step model.\n")
    assert main(["eval", "report", "--results", str(results), "--out", str(report),
                 "--command", "bash scripts/push_barrier_table.sh", "--notes", str(notes)]) == 0
    text = report.read_text()
    pacts = pacts_result["summary"]["max_reward"]
    assert f"| CFM + Transformer | PACTS | {pacts['mean']:.3f} ± {pacts['se']:.3f} |" in text
    assert "| CFM + Transformer | action-only + predicate-only |" in text
    assert "Macro F1 >= 0.95" in text and "A one-demo, 30-step model." in text
    for png in ("table_max_reward.png", "table_coherence_cfm_transformer.png"):
        assert (runs / "report" / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"]({png})" in text


def test_errors_name_the_problem(runs, capsys):
    code = main(["eval", "run", "--checkpoint", str(runs / "predicate_only" / "last"),
                 "--env-module", "sim_bridge.envs", "--out", str(runs / "x.json")])
    assert code == 2 and "has no actions" in capsys.readouterr().err
    code = main(["eval", "run", "--checkpoint", str(runs / "nowhere"), "--out", "x.json"])
    assert code == 2 and "no checkpoint at" in capsys.readouterr().err
    code = main(["eval", "run", "--checkpoint", str(runs / "pacts" / "last"), "--env",
                 "Nowhere/Env-v0", "--out", "x.json"])
    assert code == 2 and "is not registered" in capsys.readouterr().err
    code = main(["eval", "run", "--row", "a", str(runs / "pacts" / "last"), "--out", "x.json"])
    assert code == 2 and "not both" in capsys.readouterr().err
    code = main(["eval", "run", "--row", "a", str(runs / "pacts" / "last")])
    assert code == 2 and "--row needs --out-dir" in capsys.readouterr().err
    code = main(["eval", "report", "--results", str(runs / "demos" / "meta"), "--out", "r.md"])
    assert code == 2 and "not a pacts-eval/1 result" in capsys.readouterr().err
