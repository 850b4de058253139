"""Can a skill's network read one of its atoms off the observation? A cheap check before training.

A small MLP classifier (BCE) on 2 frames of a skill dataset's observation, in the skill's
representation (scripts/eval_skills.py's nets see the same features), predicts the atom at the
next frame, as belief row 0 does; it is trained on one per-skill dataset and scored (F1) on a
held-out one. Run for each training set and each representation given, so that data and
features compare on the same held-out frames. For PushBarrier's `(aligned b)`: min-max scaling
hides the last pixels of the pose error (`goal_frame` with `fine`), and segments that end the
step the effect first holds show none of the states past it, which the executor meets before
it stops the skill (`--recorder-arg after=12` with `pacts segment --keep-after 12`).

    .venv/bin/python -P scripts/probe_belief_features.py --atom "(aligned t)" \
        --train runs/pb/through_skills/align_t runs/pb/through_after_skills/align_t \
        --heldout runs/pb/heldout_after_skills/align_t \
        --representation '{observation: [{kind: goal_frame, block: t, goal: [400, 120, 0]}]}' \
        --representation '{observation: [{kind: goal_frame, block: t, goal: [400, 120, 0],
                           fine: [4.0, 0.05]}]}' --json docs/results/push_barrier_belief_probe.json
(and the same for "(aligned l)" on the align_l datasets, goal [400, 400, 0]:
docs/results/push_barrier_belief_probe_l.json)
"""

import argparse
import json
from pathlib import Path

import numpy as np
import torch
import yaml
from pacts_core.data.episodes import load_episodes
from pacts_core.data.lerobot import LeRobotDataset
from pacts_core.data.transforms import Representation
from torch import nn
from tqdm import trange


def frames(root: Path, atom: str, representation: dict) -> tuple[np.ndarray, np.ndarray]:
    """[N, 2 D'] two frames of features (the previous one clamped at an episode's start) and
    [N] the atom at the next frame (clamped at its end), over every frame of the dataset."""
    source = load_episodes(LeRobotDataset(root))
    if atom not in source.predicate_names:
        raise ValueError(f"{root}: no atom {atom!r}; it has {source.predicate_names}")
    rep = Representation.from_dict(representation, source.state_names, len(source.action_names))
    column = source.predicate_names.index(atom)
    x, y = [], []
    for episode in source.episodes:
        now = rep.state_features(episode.state)
        before = np.concatenate([now[:1], now[:-1]])
        x.append(np.concatenate([before, now], axis=1))
        labels = episode.predicates[:, column]
        y.append(np.concatenate([labels[1:], labels[-1:]]))
    return np.concatenate(x).astype(np.float32), np.concatenate(y).astype(np.float32)


def probe(train: tuple, heldout: tuple, steps: int, seed: int) -> dict:
    """Fits the classifier (min-max scaled inputs, as the skills' encoders get) and scores it."""
    torch.manual_seed(seed)
    (x, y), (x_test, y_test) = train, heldout
    low, high = x.min(0), x.max(0)
    centre, scale = (high + low) / 2, np.where(high > low, (high - low) / 2, 1.0)
    x = torch.from_numpy((x - centre) / scale)
    x_test = torch.from_numpy((x_test - centre) / scale)
    y = torch.from_numpy(y)
    net = nn.Sequential(nn.Linear(x.shape[1], 256), nn.SiLU(), nn.Linear(256, 256), nn.SiLU(),
                        nn.Linear(256, 1))
    optimiser = torch.optim.Adam(net.parameters(), 1e-3)
    generator = torch.Generator().manual_seed(seed)
    for _ in trange(steps, desc="probe", leave=False):
        batch = torch.randint(len(x), (256,), generator=generator)
        loss = nn.functional.binary_cross_entropy_with_logits(net(x[batch])[:, 0], y[batch])
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
    with torch.no_grad():
        predicted = (net(x_test)[:, 0] > 0).numpy()
    truth = y_test > 0.5
    tp, fp = int((predicted & truth).sum()), int((predicted & ~truth).sum())
    fn = int((~predicted & truth).sum())
    return {"f1": 2 * tp / max(1, 2 * tp + fp + fn), "tp": tp, "fp": fp, "fn": fn,
            "train_frames": len(x), "heldout_frames": len(x_test)}


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--atom", required=True)
    parser.add_argument("--train", type=Path, nargs="+", required=True)
    parser.add_argument("--heldout", type=Path, required=True)
    parser.add_argument("--representation", action="append", required=True,
                        help="a representation mapping in YAML, as a skill config's")
    parser.add_argument("--steps", type=int, default=8000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    torch.set_num_threads(1)
    rows = []
    for text in args.representation:
        representation = yaml.safe_load(text)
        heldout = frames(args.heldout, args.atom, representation)
        for root in args.train:
            row = {"train": str(root), "representation": representation,
                   **probe(frames(root, args.atom, representation), heldout, args.steps,
                           args.seed)}
            print(json.dumps(row), flush=True)
            rows.append(row)
    if args.json:
        args.json.write_text(json.dumps({"atom": args.atom, "heldout": str(args.heldout),
                                         "steps": args.steps, "seed": args.seed,
                                         "rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
