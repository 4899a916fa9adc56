"""navbench: SINS/Beidou/DVL integrated navigation experiments (Gao, Zhang, Wang, Sensors 2014).

The numerical core runs in JAX with 64-bit floats; importing the package turns them on.
"""

import jax

jax.config.update("jax_enable_x64", True)

__version__ = "0.1.0"
