"""Checkpoints: safetensors weights + JSON config + normaliser stats, written atomically.

Never pickle: torch.load of a pickle runs code. Layout of a checkpoint directory:
    config.json               policy config and metadata (skill, names, step)
    model.safetensors         inference weights (the EMA model)
    normalizer.safetensors    state/action min and max
    training/                 only for resume: raw weights, optimiser, scheduler, RNG
"""

import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

FORMAT = "pacts-checkpoint/1"


class CheckpointError(ValueError):
    """A checkpoint that is missing, incomplete or corrupt."""


def _tensors(state: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    return {k: v.detach().contiguous().cpu().clone() for k, v in state.items()}


def write_checkpoint(
    path: str | Path,
    *,
    config: dict[str, Any],
    weights: dict[str, torch.Tensor],
    normalizers: dict[str, torch.Tensor],
    training: dict[str, Any] | None = None,
) -> Path:
    """Writes a checkpoint into a temp dir beside `path`, then swaps it in (never half-written)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", dir=path.parent))
    try:
        (tmp / "config.json").write_text(json.dumps({"format": FORMAT, **config}, indent=2))
        save_file(_tensors(weights), tmp / "model.safetensors")
        save_file(_tensors(normalizers), tmp / "normalizer.safetensors")
        if training is not None:
            (tmp / "training").mkdir()
            save_file(_tensors(training["tensors"]), tmp / "training" / "state.safetensors")
            (tmp / "training" / "state.json").write_text(json.dumps(training["json"]))
        old = path.with_name(f".{path.name}.old")
        if path.exists():
            os.replace(path, old)
        os.replace(tmp, path)
        shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return path


def _load_tensors(file: Path) -> dict[str, torch.Tensor]:
    if not file.is_file():
        raise CheckpointError(f"checkpoint file missing: {file}")
    try:
        return load_file(file)
    except (SafetensorError, OSError, ValueError) as exc:
        raise CheckpointError(f"checkpoint file corrupt: {file}: {exc}") from None


def read_checkpoint(path: str | Path, with_training: bool = False) -> dict[str, Any]:
    """Returns {config, weights, normalizers[, training]}; raises CheckpointError naming it."""
    path = Path(path)
    if not path.is_dir():
        raise CheckpointError(f"no checkpoint at {path} (expected a directory with config.json)")
    config_file = path / "config.json"
    if not config_file.is_file():
        raise CheckpointError(f"checkpoint file missing: {config_file}")
    try:
        config = json.loads(config_file.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise CheckpointError(f"checkpoint file corrupt: {config_file}: {exc}") from None
    if not isinstance(config, dict) or config.get("format") != FORMAT:
        raise CheckpointError(f"{config_file} is not a {FORMAT} config")
    result = {
        "config": config,
        "weights": _load_tensors(path / "model.safetensors"),
        "normalizers": _load_tensors(path / "normalizer.safetensors"),
    }
    if with_training:
        state_json = path / "training" / "state.json"
        if not state_json.is_file():
            raise CheckpointError(f"{path} has no training state to resume from ({state_json})")
        try:
            json_part = json.loads(state_json.read_text())
        except json.JSONDecodeError as exc:
            raise CheckpointError(f"checkpoint file corrupt: {state_json}: {exc}") from None
        result["training"] = {
            "tensors": _load_tensors(path / "training" / "state.safetensors"),
            "json": json_part,
        }
    return result


def optimizer_to_flat(state: dict[str, Any]) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """Splits an optimiser state_dict into safetensors-able tensors and JSON-able rest."""
    tensors, scalars = {}, {}
    for pid, entries in state["state"].items():
        for key, value in entries.items():
            if torch.is_tensor(value):
                tensors[f"optimizer.{pid}.{key}"] = value
            else:
                scalars[f"{pid}.{key}"] = value
    return tensors, {"param_groups": state["param_groups"], "scalars": scalars}


def optimizer_from_flat(tensors: dict[str, torch.Tensor], meta: dict[str, Any]) -> dict[str, Any]:
    state: dict[int, dict[str, Any]] = {}
    for name, value in tensors.items():
        if name.startswith("optimizer."):
            _, pid, key = name.split(".", 2)
            state.setdefault(int(pid), {})[key] = value
    for name, value in meta["scalars"].items():
        pid, key = name.split(".", 1)
        state.setdefault(int(pid), {})[key] = value
    return {"state": state, "param_groups": meta["param_groups"]}


def export_checkpoint(source: str | Path, target: str | Path, half: bool = True) -> Path:
    """A deployment copy: inference weights only (float16 when `half`), no training state.
    Loading casts the weights back to the model's float32 parameters."""
    data = read_checkpoint(source)
    weights = data["weights"]
    if half:
        weights = {k: v.half() if v.is_floating_point() else v for k, v in weights.items()}
    config = {k: v for k, v in data["config"].items() if k != "format"}
    return write_checkpoint(target, config=config, weights=weights, normalizers=data["normalizers"])
