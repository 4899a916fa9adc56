"""The paper's 17-state nonlinear error model (eqs. 1-13, 16) and measurement functions (eqs. 17-18)."""
