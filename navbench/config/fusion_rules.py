"""The fusion rules of section 3.2 by name, and the local filters each makes of a row's sensors.

paper        the printed information sum of the two local filters' estimates (cases (a)-(d))
paper_exact  the same cases, the local filters' shared prior counted once (the default)
federated    Carlson's federated filter: one local filter per sensor, information shared
centralized  one filter applying every sensor's samples at its own tick

A rule added from outside the package (navbench.fusion.rules.register_rule) joins RULES and
FUSING here, and CASE_RULES if it fuses from the fusion centre's prediction.
"""

from __future__ import annotations

RULES = ["paper", "paper_exact", "federated", "centralized"]
FUSING = ["paper", "paper_exact", "federated"]  # rules that combine several local filters
CASE_RULES = ["paper", "paper_exact"]  # rules that keep no local filter: every sensor updates the centre's prior


def register(name: str, keeps_local_filters: bool) -> None:
    """A new fusing rule's name (navbench.fusion.rules.register_rule registers its step): with
    keeps_local_filters one local filter per sensor (as federated), else none (as the paper's)."""
    if name in RULES:
        raise ValueError(f"fusion rule {name!r} is already registered")
    RULES.append(name)
    FUSING.append(name)
    if not keeps_local_filters:
        CASE_RULES.append(name)


def resolve(rule: str | None, sensors) -> tuple[str, tuple[tuple[int, ...], ...]]:
    """(rule as run, local filters): 'single' for one sensor or `centralized` (one filter of
    every sensor), else the rule (default paper_exact). Local filters are tuples of indices
    into `sensors`; the paper rules keep none (both sensors update the fusion centre's prior)."""
    indices = tuple(range(len(sensors)))
    if rule == "centralized" or len(indices) == 1:
        return "single", (indices,)
    rule = rule or "paper_exact"
    if rule in CASE_RULES:
        return rule, ()
    return rule, tuple((i,) for i in indices)
