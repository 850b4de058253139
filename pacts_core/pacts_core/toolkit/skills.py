"""The skills map: skill name -> the PDDL effects that say the skill is done."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from pacts_core.toolkit.predicates import GroundDomain, SkillEffects


def skills_from_mapping(mapping: dict[str, Any], domain: GroundDomain) -> dict[str, SkillEffects]:
    """Accepts per skill a ground action string '(pack red)', a mapping with 'action' (the
    planner's skills format; other keys such as 'node' are ignored), or explicit
    {'add': [...], 'del': [...]} atom lists."""
    if not isinstance(mapping, dict) or not mapping:
        raise ValueError(f"the skills map must be a non-empty mapping, got {mapping!r}")
    skills = {}
    for skill, spec in mapping.items():
        where = f"skill {skill!r}"
        if isinstance(spec, str):
            spec = {"action": spec}
        if not isinstance(spec, dict):
            raise ValueError(f"{where}: expected an action string or a mapping, got {spec!r}")
        if "action" in spec:
            try:
                skills[skill] = domain.action_effects(spec["action"])
            except ValueError as exc:
                raise ValueError(f"{where}: {exc}") from None
            continue
        unknown = sorted(set(spec) - {"add", "del"})
        if unknown:
            raise ValueError(f"{where}: unknown key(s) {unknown}; use 'action' or 'add'/'del'")
        add = tuple(domain.check_atom(a, f"{where} add") for a in spec.get("add", []))
        delete = tuple(domain.check_atom(a, f"{where} del") for a in spec.get("del", []))
        try:
            skills[skill] = SkillEffects(add=add, delete=delete)
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None
    return skills


def load_skills(path: str | Path, domain: GroundDomain) -> dict[str, SkillEffects]:
    """Read a skills YAML file: either the map itself or a file with a top-level 'skills' key."""
    data = yaml.safe_load(Path(path).read_text())
    if isinstance(data, dict) and isinstance(data.get("skills"), dict):
        data = data["skills"]
    try:
        return skills_from_mapping(data, domain)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
