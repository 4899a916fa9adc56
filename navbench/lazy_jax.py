"""jax, jax.numpy and jax.jit for the modules that the commands without a run import
(earth, gnss, trajectory): JAX is imported at the first attribute looked up on `jax` or `jnp`,
or the first call of a `jit` function, not when the module is (issue 22 item 4)."""

import functools
import importlib


class _Module:
    """A module imported at the first public attribute looked up on it."""

    def __init__(self, name: str):
        self._name = name

    def __getattr__(self, attr):  # only for what the instance lacks
        if attr.startswith("_"):  # copy and pickle probe dunders before __init__ ran
            raise AttributeError(attr)
        return getattr(importlib.import_module(self._name), attr)


jax = _Module("jax")
jnp = _Module("jax.numpy")


def jit(fun):
    """jax.jit(fun), made at the first call."""
    jitted = functools.cache(lambda: jax.jit(fun))

    @functools.wraps(fun)
    def call(*args, **kwargs):
        return jitted()(*args, **kwargs)

    return call
