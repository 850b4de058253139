"""Evaluation results -> one Markdown report with tables, target checks and PNG plots.

Results are grouped into settings by the actor's (objective, backbone); within a setting the
rows are PACTS, the action-only + predicate-only pair and the multi-task baseline.
"""

import math
import os
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # files only: no display on these machines
import matplotlib.pyplot as plt  # noqa: E402

PAIR = "action_only+predicate_only"
APPROACH_ORDER = ("pacts", PAIR, "multitask", "action_only")
APPROACH_LABELS = {
    "pacts": "PACTS",
    PAIR: "action-only + predicate-only",
    "multitask": "multi-task",
    "action_only": "action-only",
}
OBJECTIVE_LABELS = {"ddpm": "DDPM", "cfm": "CFM"}
BACKBONE_LABELS = {"unet": "UNet", "transformer": "Transformer"}
COLORS = {
    "pacts": "tab:blue",
    PAIR: "tab:orange",
    "multitask": "tab:green",
    "action_only": "tab:red",
}
TARGET_REWARD = 0.9
TARGET_F1 = 0.95
TARGET_CONS = 0.95


def setting_of(result: dict[str, Any]) -> tuple[str, str]:
    return result["policy"]["objective"], result["policy"]["backbone"]


def setting_name(setting: tuple[str, str]) -> str:
    objective, backbone = setting
    return (
        f"{OBJECTIVE_LABELS.get(objective, objective)} + {BACKBONE_LABELS.get(backbone, backbone)}"
    )


def _setting_key(setting: tuple[str, str]):
    objective, backbone = setting
    return (
        list(OBJECTIVE_LABELS).index(objective) if objective in OBJECTIVE_LABELS else 99,
        list(BACKBONE_LABELS).index(backbone) if backbone in BACKBONE_LABELS else 99,
        setting,
    )


def group(results: list[dict[str, Any]]) -> dict[tuple[str, str], dict[str, dict[str, Any]]]:
    """setting -> approach label -> result, settings and approaches in table order."""
    groups: dict[tuple[str, str], dict[str, dict[str, Any]]] = {}
    for result in results:
        label = result["policy"]["label"]
        rows = groups.setdefault(setting_of(result), {})
        if label in rows:
            raise ValueError(
                f"two results for {label} in setting {setting_name(setting_of(result))}"
            )
        rows[label] = result
    order = {a: i for i, a in enumerate(APPROACH_ORDER)}
    return {
        s: dict(sorted(groups[s].items(), key=lambda kv: order.get(kv[0], 99)))
        for s in sorted(groups, key=_setting_key)
    }


def _stat(result: dict[str, Any], key: str) -> tuple[float, float] | None:
    entry = result["summary"].get(key)
    if entry is None:
        return None
    se = entry["se"]
    return entry["mean"], (math.nan if se is None else se)


def _fmt(stat, digits: int = 3) -> str:
    if stat is None:
        return "—"
    mean, se = stat
    return f"{mean:.{digits}f}" if math.isnan(se) else f"{mean:.{digits}f} ± {se:.{digits}f}"


def _curve(result: dict[str, Any], key: str, baseline: str | None = None):
    summary = result["summary"]
    if baseline is not None:
        summary = summary.get("baselines", {}).get(baseline, {})
    entry = summary.get(key)
    if entry is None:
        return None
    se = [math.nan if v is None else v for v in entry["se"]]
    return entry["mean"], se


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(r) + " |" for r in rows]


def policy_table(groups) -> list[str]:
    header = [
        "Setting",
        "Approach",
        "Max Reward",
        "Steps to Max Reward",
        "Success",
        "Macro F1",
        "Precision",
        "Recall",
        "Accuracy",
        "min_h CrossCons(h)",
    ]
    rows = []
    for setting, results in groups.items():
        for label, r in results.items():
            cons = _curve(r, "cross_cons")
            rows.append(
                [
                    setting_name(setting),
                    APPROACH_LABELS.get(label, label),
                    _fmt(_stat(r, "max_reward")),
                    _fmt(_stat(r, "steps_to_max_reward"), 0),
                    _fmt(_stat(r, "success"), 2),
                    _fmt(_stat(r, "f1")),
                    _fmt(_stat(r, "precision")),
                    _fmt(_stat(r, "recall")),
                    _fmt(_stat(r, "accuracy")),
                    "—" if cons is None else f"{min(cons[0]):.3f}",
                ]
            )
    return _table(header, rows)


def coherence_table(groups) -> list[str]:
    """CrossCons / CrossBrier / CrossNLL at h = 1, H/2, H for the model and both baselines."""
    rows, horizon = [], None
    for setting, results in groups.items():
        for label, r in results.items():
            for name, baseline in (
                ("model", None),
                ("constant 0.5", "constant"),
                ("base rate", "base_rate"),
            ):
                curves = [
                    _curve(r, k, baseline) for k in ("cross_cons", "cross_brier", "cross_nll")
                ]
                if curves[0] is None:
                    continue
                horizon = len(curves[0][0])
                picks = sorted({0, horizon // 2 - 1, horizon - 1})
                cells = [f"{c[0][i]:.3f}" for c in curves for i in picks]
                rows.append(
                    [setting_name(setting), APPROACH_LABELS.get(label, label), name, *cells]
                )
    if horizon is None:
        return ["No result has beliefs."]
    picks = sorted({1, horizon // 2, horizon})
    header = ["Setting", "Approach", "Beliefs"] + [
        f"{m}({h})" for m in ("CrossCons", "CrossBrier", "CrossNLL") for h in picks
    ]
    return _table(header, rows)


def per_atom_table(groups, key: str) -> list[str]:
    """One column per atom: the summary's per-atom `key` (f1_per_predicate, reached)."""
    names = None
    rows = []
    for setting, results in groups.items():
        for label, r in results.items():
            per = r["summary"].get(key)
            if per is None:
                continue
            names = r["predicate_names"]
            rows.append(
                [
                    setting_name(setting),
                    APPROACH_LABELS.get(label, label),
                    *[f"{m:.3f}" if key != "reached" else f"{m:.2f}" for m in per["mean"]],
                ]
            )
    if names is None:
        return ["No result has beliefs."]
    return _table(["Setting", "Approach", *[f"`{n}`" for n in names]], rows)


def target_checks(groups) -> list[dict[str, Any]]:
    """The targets set for PACTS, per setting: what was asked, the measured value, met or missed."""
    checks = []

    def check(setting, target, value, met):
        checks.append(
            {"setting": setting_name(setting), "target": target, "value": value, "met": bool(met)}
        )

    for setting, results in groups.items():
        pacts = results.get("pacts")
        if pacts is None:
            continue
        reward = _stat(pacts, "max_reward")
        pair = results.get(PAIR)
        if pair is not None:
            base = _stat(pair, "max_reward")
            # one SE of the difference of two independent means
            se = math.sqrt(sum(0.0 if math.isnan(s) else s * s for s in (reward[1], base[1])))
            check(
                setting,
                "Max Reward >= action-only's (within one SE)",
                f"{reward[0]:.3f} vs {base[0]:.3f} (SE of difference {se:.3f})",
                reward[0] >= base[0] - se,
            )
        if setting == ("ddpm", "unet"):
            check(
                setting,
                f"Max Reward >= {TARGET_REWARD}",
                f"{reward[0]:.3f}",
                reward[0] >= TARGET_REWARD,
            )
        f1 = _stat(pacts, "f1")
        check(setting, f"Macro F1 >= {TARGET_F1}", f"{f1[0]:.3f}", f1[0] >= TARGET_F1)
        for label in (PAIR, "multitask"):
            other = _stat(results[label], "f1") if label in results else None
            if other is not None:
                check(
                    setting,
                    f"Macro F1 >= {APPROACH_LABELS[label]}'s",
                    f"{f1[0]:.3f} vs {other[0]:.3f}",
                    f1[0] >= other[0],
                )
        cons = _curve(pacts, "cross_cons")
        worst = min(range(len(cons[0])), key=lambda i: cons[0][i])
        check(
            setting,
            f"CrossCons(h) >= {TARGET_CONS} for every h",
            f"min {cons[0][worst]:.3f} at h = {worst + 1}",
            cons[0][worst] >= TARGET_CONS,
        )
    return checks


def plot_coherence(setting, results, path: Path) -> Path:
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    keys = (
        ("cross_cons", "CrossCons(h)"),
        ("cross_brier", "CrossBrier(h)"),
        ("cross_nll", "CrossNLL(h)"),
    )
    reference = results.get("pacts") or next(iter(results.values()))
    for ax, (key, title) in zip(axes, keys, strict=True):
        for label, r in results.items():
            curve = _curve(r, key)
            if curve is None:
                continue
            mean, se = curve
            h = range(1, len(mean) + 1)
            ax.plot(h, mean, color=COLORS.get(label), label=APPROACH_LABELS.get(label, label))
            low = [m - (0 if math.isnan(s) else s) for m, s in zip(mean, se, strict=True)]
            high = [m + (0 if math.isnan(s) else s) for m, s in zip(mean, se, strict=True)]
            ax.fill_between(h, low, high, color=COLORS.get(label), alpha=0.2)
        for baseline, style, name in (
            ("constant", "--", "constant 0.5"),
            ("base_rate", ":", "base rate"),
        ):
            curve = _curve(reference, key, baseline)
            if curve is not None:
                ax.plot(range(1, len(curve[0]) + 1), curve[0], style, color="gray", label=name)
        ax.set_title(title)
        ax.set_xlabel("open-loop step h")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(
        f"{setting_name(setting)}: coherence over open-loop chunks (baselines on PACTS's chunks)",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_rewards(groups, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(8, 3.6))
    labels = [a for a in APPROACH_ORDER if any(a in rows for rows in groups.values())]
    width = 0.8 / max(len(labels), 1)
    for i, label in enumerate(labels):
        xs, means, ses = [], [], []
        for x, rows in enumerate(groups.values()):
            if label in rows:
                mean, se = _stat(rows[label], "max_reward")
                xs.append(x + (i - (len(labels) - 1) / 2) * width)
                means.append(mean)
                ses.append(0.0 if math.isnan(se) else se)
        ax.bar(
            xs,
            means,
            width,
            yerr=ses,
            capsize=3,
            color=COLORS.get(label),
            label=APPROACH_LABELS.get(label, label),
        )
    ax.set_xticks(range(len(groups)), [setting_name(s) for s in groups])
    ax.set_ylabel("Max Reward (mean ± SE)")
    ax.set_ylim(0, 1.05)
    ax.axhline(TARGET_REWARD, color="gray", ls="--", lw=0.8)
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def budget_table(groups) -> list[str]:
    rows = []
    for setting, results in groups.items():
        for label, r in results.items():
            policy = r["policy"]
            parts = [policy] + ([policy["beliefs"]] if policy.get("beliefs") else [])
            train = " + ".join(
                f"{p['approach']}: {p['train_steps']} steps x batch {p['batch_size']}"
                for p in parts
            )
            episodes = r["per_seed"]
            steps = sum(e["steps"] for e in episodes)
            rows.append(
                [
                    setting_name(setting),
                    APPROACH_LABELS.get(label, label),
                    train,
                    str(len(episodes)),
                    str(steps),
                    f"{r['episode_seconds']:.0f}",
                ]
            )
    return _table(
        [
            "Setting",
            "Approach",
            "Training",
            "Episodes",
            "Env steps",
            "Rollout s (sum over episodes)",
        ],
        rows,
    )


def method_text(cfg: dict[str, Any], env: dict[str, Any]) -> str:
    """One paragraph saying how every number in the report was measured."""
    seeds = f"{cfg['first_seed']}..{cfg['first_seed'] + cfg['num_seeds'] - 1}"
    every = "" if cfg["coherence_every"] == 1 else f"{cfg['coherence_every']}-th "
    return (
        f"Environment `{env['env_id']}` (state observations, episode limit "
        f"{env['max_steps'] or 'as registered'} steps); {cfg['num_seeds']} seeded episodes per "
        f"row (seeds {seeds}); receding horizon: sample a chunk, execute "
        f"{cfg['execute_steps']} actions, re-observe. Every value is mean ± SE over the seeds. "
        f"Predicate metrics score the thresholded (>= {cfg['threshold']}) next-step beliefs "
        "z_(t+1) at every decision point against the oracle at t+1 (macro over atoms; 0/0 "
        f"counts as 1). Coherence: at every {every}decision point the env is branched "
        f"({cfg['branch']}) and the whole chunk runs open loop; belief row h-1 is scored against "
        "the oracle after h actions."
    )


def write_report(
    results: list[dict[str, Any]],
    out: str | Path,
    *,
    plots_dir: str | Path | None = None,
    title: str = "Evaluation",
    command: str | None = None,
    notes: list[str] = (),
) -> Path:
    """Writes `out` (Markdown) and its PNGs into `plots_dir` (default: beside `out`)."""
    if not results:
        raise ValueError("no results to report")
    out = Path(out)
    plots_dir = Path(plots_dir) if plots_dir is not None else out.parent
    plots_dir.mkdir(parents=True, exist_ok=True)
    out.parent.mkdir(parents=True, exist_ok=True)
    groups = group(results)
    first = results[0]
    cfg, env = first["config"], first["env"]

    def link(path: Path) -> str:
        return os.path.relpath(path, out.parent)

    lines = [f"# {title}", ""]
    if command:
        lines += [f"Made by `{command}`.", ""]
    lines += [
        method_text(cfg, env),
        "",
        "## Policy and predicates",
        "",
        *policy_table(groups),
        "",
        f"![Max Reward]({link(plot_rewards(groups, plots_dir / f'{out.stem}_max_reward.png'))})",
        "",
        "## Coherence over open-loop chunks",
        "",
        *coherence_table(groups),
        "",
    ]
    for setting, rows in groups.items():
        png = plot_coherence(
            setting, rows, plots_dir / f"{out.stem}_coherence_{'_'.join(setting)}.png"
        )
        lines += [f"![{setting_name(setting)}]({link(png)})", ""]
    lines += [
        "## Macro F1 per atom",
        "",
        *per_atom_table(groups, "f1_per_predicate"),
        "",
        "## Atoms reached",
        "",
        "Fraction of episodes in which the oracle showed each atom at some step: how far the "
        "policies get through the task, which a sparse reward does not show.",
        "",
        *per_atom_table(groups, "reached"),
        "",
        "## Targets",
        "",
        *_table(
            ["Setting", "Target", "Measured", "Status"],
            [
                [c["setting"], c["target"], c["value"], "met" if c["met"] else "**missed**"]
                for c in target_checks(groups)
            ],
        ),
        "",
        "## Compute budget",
        "",
        *budget_table(groups),
        "",
    ]
    for note in notes:
        lines += [note.rstrip(), ""]
    out.write_text("\n".join(lines))
    return out
