"""The array shapes of the error model's signatures, as jaxtyping annotations (no runtime
checking): the 17 error states of error_state (STATE_NAMES), 3-vectors and rotation matrices of n'
and b, S satellites; numpy arrays of N IMU samples for the alignment. Named here, not spelt in
each signature, so that linters do not read the shape strings as forward references (F722)."""

import jax
import numpy as np
from jaxtyping import Float

ErrorState = Float[jax.Array, "17"]  # X, in error_state.STATE_NAMES' order
ErrorStates = Float[jax.Array, "*batch 17"]  # X, broadcasting over leading axes
ErrorCov = Float[jax.Array, "17 17"]
Scalar = Float[jax.Array, ""]
Scalars = Float[jax.Array, "*batch"]
Vector2 = Float[jax.Array, "2"]  # East, North
Vector3 = Float[jax.Array, "3"]
Vectors3 = Float[jax.Array, "*batch 3"]
Dcm = Float[jax.Array, "3 3"]
Dcms = Float[jax.Array, "*batch 3 3"]
PerSatellite = Float[jax.Array, "S"]
Ranges = Float[jax.Array, "2*S"]  # [rho_1..rho_S, rhodot_1..rhodot_S]
Increments = Float[np.ndarray, "N 3"]  # IMU increments
Rotation = Float[np.ndarray, "3 3"]
AttitudeSigma = Float[np.ndarray, "3"]
BiasSensitivity = Float[np.ndarray, "3 5"]
