"""The fusion rules (paper section 3.2): each rule's step, called at every filter step of the loop
(navbench.fusion.loop), in RULES by name (the names in navbench.config.fusion_rules):
fuse(setup, num, carry, inp, predict, update_if_sampled) -> (fused state, local filters' states).

paper: (a) BD only: X_f = X_1; (b) DVL only: X_f = X_2; (c) both: P_f^-1 = P_1^-1 + P_2^-1,
X_f = P_f (P_1^-1 X_1 + P_2^-1 X_2); (d) none: X_f = X_f(k|k-1), the fusion centre's time update
with the same filter. Both local filters then take X_f as their estimate and keep their own
covariance (docs/model.md: without this reset, case (b) feeds SINS/DVL's estimate of the position
it cannot observe into the SINS); paper_exact counts their shared prior once. federated: the same
information sum every tick, then X_i = X_f, P_i = P_f / beta_i, with process noise Q / beta_i in
each local filter (Carlson's information sharing). single: one filter (one sensor, or
"centralized": both sensors, each sample applied at its own tick), X_f = X_1.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from navbench.config import fusion_rules
from navbench.filters.combine import fuse_all, information_sum, information_sum_exact, with_moments


def _fuse_cases(exact: bool, prior, inp, update_if_sampled):
    """Section 3.2's cases over the sensors, every local filter starting from the fusion
    centre's prediction `prior`: (d) no sample, X_f = prior; (a), (b) one sensor's sample,
    X_f = its update; (c) several, each further update combined into X_f by the rule
    (paper: the information sum of the updates; paper_exact, exact: that sum with the shared
    prior counted once, from each further update's innovation)."""
    fused, started = prior, jnp.bool_(False)
    for i, ticks in enumerate(inp.aiding):
        updated, innov = update_if_sampled(i, prior)

        def combine(f, updated=updated, innov=innov):
            if exact:
                return with_moments(prior, *information_sum_exact(f.x, f.P, prior.x, prior.P, innov))
            return with_moments(prior, *information_sum(f.x, f.P, updated.x, updated.P))

        branch = jnp.where(ticks.flag, jnp.where(started, 2, 1), 0)
        fused = jax.lax.switch(branch, [lambda f: f, lambda f, u=updated: u, combine], fused)
        started = started | ticks.flag
    return fused


def _cases(exact: bool):
    """The paper's rules: no local filter kept, the cases fused from the centre's prediction."""

    def fuse(setup, num, carry, inp, predict, update_if_sampled):
        return _fuse_cases(exact, predict(carry.fused, 1.0), inp, update_if_sampled), []

    return fuse


def local_filters(setup, num, carry, predict, update_if_sampled) -> list:
    """Each local filter predicted (process noise / its beta) and updated with its sensors' samples."""
    out = []
    for j, sensors in enumerate(setup.local_filters):
        state = predict(carry.locals[j], num.betas[j])
        for i in sensors:
            state = update_if_sampled(i, state)[0]
        out.append(state)
    return out


def _federated(setup, num, carry, inp, predict, update_if_sampled):
    """Carlson's federated filter: the local filters' information summed, each reset to the sum / beta."""
    locals_ = local_filters(setup, num, carry, predict, update_if_sampled)
    x_f, P_f = fuse_all(locals_)
    return with_moments(carry.fused, x_f, P_f), [
        with_moments(s, x_f, P_f / num.betas[j]) for j, s in enumerate(locals_)
    ]


def _single(setup, num, carry, inp, predict, update_if_sampled):
    """One filter of every sensor (centralized, or a row of one sensor): the centre is that filter."""
    locals_ = local_filters(setup, num, carry, predict, update_if_sampled)
    return with_moments(carry.fused, locals_[0].x, locals_[0].P), locals_


RULES = {"paper": _cases(False), "paper_exact": _cases(True), "federated": _federated, "single": _single}


def register_rule(name: str, fuse, keeps_local_filters: bool = True) -> None:
    """Add a fusion rule, accepted by the config (config.fusion_rules) and run by the loop: fuse(setup,
    num, carry, inp, predict, update_if_sampled) -> (fused state, the local filters' states) at every
    filter step, with one local filter per sensor (keeps_local_filters) or none (as the paper's)."""
    fusion_rules.register(name, keeps_local_filters)
    RULES[name] = fuse
