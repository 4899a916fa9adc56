"""How a figure is written in the report's tables and notes (markdown, LaTeX; compare's
markdown): fixed decimals or significant digits, and beyond +-LARGE (a diverged run's error, up
to 300 digits, or an infinity) '> 1e6' or '< -1e6'. CSV keeps full precision.
"""

from __future__ import annotations

import math

LARGE, LARGE_TEXT = 1e6, "1e6"  # a figure beyond +-LARGE is printed '> 1e6' / '< -1e6' in tables and notes (fixed)


def fixed(x, digits: int = 1, none: str = "") -> str:
    """A figure of a table or note with `digits` decimals: `none` for None, an int as is, and
    beyond +-LARGE (a diverged run's, up to 300 digits, or an infinity) '> 1e6' or '< -1e6'."""
    if x is None:
        return none
    if isinstance(x, int):
        return str(x)
    if abs(x) > LARGE:
        return f"> {LARGE_TEXT}" if x > 0 else f"< -{LARGE_TEXT}"
    return f"{x:.{digits}f}"


def significant(x: float, digits: int = 3) -> str:
    """x to `digits` significant digits without an exponent: 361.09 -> '361', 1.00107 -> '1.00';
    beyond +-LARGE as fixed() prints it."""
    if x is None or not math.isfinite(x) or x == 0 or abs(x) > LARGE:
        return fixed(x, 0)
    return f"{x:.{max(0, digits - 1 - math.floor(math.log10(abs(x))))}f}"
