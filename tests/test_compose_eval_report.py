"""compose-eval's goal set and report, from hand-made result rows (no graph needed)."""

from pacts_ros.compose_eval import all_goals, goal_text, report


def row(goal, perturbed, success, perturbations=(), seen=None, replans=0, lags=()):
    return {"goal": goal, "perturbed": perturbed, "success": success, "result": "FAILED",
            "message": "no plan", "replans": replans, "seconds": 10.0,
            "goal_to_first_action_ms": 50.0, "perturbations": list(perturbations),
            "perturbation_seen": seen, "skill_rate_hz": 20.0, "belief_lag_s": list(lags)}


def test_the_goals_are_the_15_nonempty_subsets_of_four_cubes():
    goals = all_goals()
    assert len(goals) == 15 == len(set(goals))
    assert goal_text(("red",)) == "(packed red)"
    assert goal_text(("red", "blue")) == "(and (packed red) (packed blue))"


def test_the_report_counts_success_and_the_perturbations_that_landed():
    rows = [row("(packed red)", False, True, lags=[0.3]), row("(packed blue)", False, False),
            row("(and (packed red) (packed blue))", True, True, ["unpack red"], True, 1),
            row("(and (packed red) (packed green))", True, False, ["unpack red"], True, 2),
            row("(packed green)", True, True)]
    text = report(rows, seeds=1, wall_s=60.0)
    assert "| no perturbation | 2 | 50.0% | 0.00 | 10.0 | 50 | 20.0 | 0 | 0 | 0.30 |" in text
    assert "| with perturbation | 3 | 66.7% | 1.00 | 10.0 | 50 | 20.0 | 2 | 1 | nan |" in text
    assert "| `(packed blue)` | no | FAILED: no plan | 0 | 10.0 |" in text


def test_robosuite_goals_ask_for_objects_in_their_bins():
    goals = all_goals("robosuite_pick_place")
    assert len(goals) == 15 and ("milk", "bread", "cereal", "can") in goals
    assert goal_text(("milk", "can"), "robosuite_pick_place") == "(and (in_bin milk) (in_bin can))"
    text = report([row("(in_bin milk)", True, True, ["knock milk"], True, 1)], seeds=1,
                  wall_s=60.0, env="robosuite_pick_place")
    assert "robosuite PickPlace" in text and "`knock o`" in text
    assert "| with perturbation | 1 | 100.0% | 1.00 |" in text


def test_push_barrier_goals_align_blocks_and_the_closing_lands_in_the_first_transit():
    goals = all_goals("push_barrier")
    assert goals == [("t",), ("l",), ("t", "l")]
    assert goal_text(("t", "l"), "push_barrier") == "(and (aligned t) (aligned l))"
    text = report([row("(aligned t)", True, True, ["close_barrier"], True, 1)], seeds=1,
                  wall_s=60.0, env="push_barrier")
    assert ("`close_barrier`, sent 2 s after (barrier_open) holds for a goal object, unless "
            "(through o) holds for one already." in text)
