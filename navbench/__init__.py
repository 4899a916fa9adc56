"""navbench: SINS/Beidou/DVL integrated navigation experiments (Gao, Zhang, Wang, Sensors 2014).

Frames and names, once for the whole package (docs/model.md gives the conventions' reasons):

    n            navigation frame, local level East-North-Up (ENU), at the true position
    n'           the SINS's computed navigation frame (eq. 5: C_b^n = C_n'^n C_b^n')
    b            body frame, Right-Forward-Up (RFU); heading clockwise from North
    e, i         Earth-fixed (ECEF, WGS-84) and inertial frames
    c_ab         the DCM C_a^b taking a vector from frame a to frame b: c_bn = C_b^n, c_nb = C_n^b,
                 c_nn = C_n'^n, c_ne = C_n^e (earth.c_ne)
    w_ab_c       the rate of frame b relative to a, resolved in c (w_ib_b = w_ib^b, the gyros');
                 omega_ie_n = w_ie^n (earth); the Earth's, transport and inertial rates w_ie, w_en, w_in
    *_c, *_t     computed (by the SINS, from the estimates) and true values of one quantity
    nom          the SINS solution (Nominal) about which the 17 error states are defined:
                 estimate = SINS minus error state (models.error_state.corrected)
    errors       computed minus true; an estimation error is estimate minus truth
    units        SI inside (rad, m, s); config keys and columns carry their unit (_deg, _mps, ...)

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
