"""Figures (matplotlib, no display needed)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from navbench import earth  # noqa: E402


def track_figure(lat_deg, lon_deg):
    """The sailing track (the paper's Figure 4): East and North displacement from the start, km."""
    lat0 = np.deg2rad(lat_deg[0])
    r_m, r_n = (float(r) for r in earth.radii(lat0))
    north = np.deg2rad(lat_deg - lat_deg[0]) * r_m / 1e3
    east = np.deg2rad(lon_deg - lon_deg[0]) * r_n * np.cos(lat0) / 1e3
    fig, ax = plt.subplots(figsize=(6, 5), constrained_layout=True)
    ax.plot(east, north, lw=1.5)
    ax.plot(east[0], north[0], "go", label="start")
    ax.plot(east[-1], north[-1], "rs", label="end")
    ax.set_xlabel("East (km)")
    ax.set_ylabel("North (km)")
    ax.set_title("Sailing track of the vehicle (paper Figure 4)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right")
    return fig


def save_figure(fig, stem) -> list[str]:
    """Save a figure as PNG and SVG next to each other; returns the paths."""
    paths = [f"{stem}.png", f"{stem}.svg"]
    for p in paths:
        fig.savefig(p, dpi=120)
    plt.close(fig)
    return paths


TABLE_COLUMNS = (("max_north_error_m", "North error (m)"), ("max_east_error_m", "East error (m)"),
                 ("max_position_error_m", "Position error (m)"), ("rmse_position_m", "RMSE (m)"),
                 ("final_position_error_m", "Final (m)"))


def markdown_table(results: list[dict]) -> str:
    """Rows of run results (metrics.json contents) as the paper's table of maximal errors."""
    head = "| Row | " + " | ".join(label for _, label in TABLE_COLUMNS) + " |"
    lines = [head, "|" + "---|" * (len(TABLE_COLUMNS) + 1)]
    for r in results:
        cells = [f"{r['metrics'][k]:.1f}" for k, _ in TABLE_COLUMNS]
        name = r["row"] + (" (diverged)" if r.get("diverged") else "")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
