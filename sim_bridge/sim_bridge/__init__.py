"""Simulators, scripted experts and predicate oracles; importing it registers the envs."""

from sim_bridge import envs  # noqa: F401  (registers the gymnasium ids)
