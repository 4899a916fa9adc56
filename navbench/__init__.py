"""navbench: SINS/Beidou/DVL integrated navigation experiments (Gao, Zhang, Wang, Sensors 2014).

The numerical core runs in JAX with 64-bit floats. Importing the package turns them on without
importing JAX (JAX reads JAX_ENABLE_X64 when it is imported; child processes inherit it), so
that the commands which need no JAX start at once (docs/performance.md).
"""

import os
import sys

os.environ["JAX_ENABLE_X64"] = "1"
if "jax" in sys.modules:  # imported before navbench: too late for the variable
    sys.modules["jax"].config.update("jax_enable_x64", True)

__version__ = "0.1.0"
