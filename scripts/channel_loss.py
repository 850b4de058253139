"""A skill checkpoint's training loss per generated channel: which actions and beliefs it ignores.

    .venv/bin/python -P scripts/channel_loss.py runs/robosuite/runs/pick_place_can/last
A binary channel (gripper command, belief) whose loss stays near its value at the start of
training is one the skill samples at random from every observation.
"""

import argparse
import json

from pacts_core.training.diagnostics import channel_losses, checkpoint_trainer


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("checkpoint", help="a training checkpoint folder (weights and config)")
    parser.add_argument("--dataset", nargs="*", help="default: the datasets it was trained on")
    parser.add_argument("--batches", type=int, default=8)
    args = parser.parse_args()
    losses = channel_losses(checkpoint_trainer(args.checkpoint, args.dataset), args.batches)
    print(json.dumps({"checkpoint": args.checkpoint, "mean": sum(losses.values()) / len(losses),
                      "channels": losses}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
