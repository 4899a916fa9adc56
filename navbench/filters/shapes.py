"""The array shapes of the filters' signatures, as jaxtyping annotations (no runtime checking): n
states, m measurement rows, p sigma points, T steps of a sequence. Named here, not spelt in each
signature, so that linters do not read the shape strings as forward references (F722)."""

import jax
from jaxtyping import Bool, Float, Int

Mean = Float[jax.Array, "n"]  # a state mean x
Cov = Float[jax.Array, "n n"]  # P, Q, a transition matrix F, a square root S of P
Obs = Float[jax.Array, "m"]  # a measurement z, its prediction, an innovation y
ObsCov = Float[jax.Array, "m m"]  # R, the innovation covariance, its square root
CrossCov = Float[jax.Array, "n m"]  # P_xz, a gain K
Jacobian = Float[jax.Array, "m n"]  # H = dh/dx
Mask = Bool[jax.Array, "m"]  # the measurement rows present
StateSpread = Float[jax.Array, "n p"]  # the sigma points' deviations from the mean
ObsSpread = Float[jax.Array, "m p"]  # their images' deviations from the predicted mean
Weights = Float[jax.Array, "p"]  # sigma-point weights
Scalar = Float[jax.Array, ""]
Root = Float[jax.Array, "n k"]  # a matrix A whose A A^T is a covariance
Flag = Bool[jax.Array, ""]
Count = Int[jax.Array, ""]
ObsSeries = Float[jax.Array, "T m"]  # the measurements of every step
MaskSeries = Bool[jax.Array, "T m"]
MeanSeries = Float[jax.Array, "T n"]
CovSeries = Float[jax.Array, "T n n"]
