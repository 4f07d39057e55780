"""Figures (matplotlib, PNG, no display needed)."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from mjx_quad.curves import RISE_LEVEL  # noqa: E402


def learning_curves(curves: dict, path: str | Path, title: str = "") -> Path:
    """Mean +- std over seeds of evaluation return vs env steps, one line per entry.

    `curves` maps a label to (steps (n,), returns (seeds, n)); NaN points are skipped.
    """
    fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
    for label, (steps, returns) in curves.items():
        returns = np.atleast_2d(np.asarray(returns, dtype=float))
        mean, std = np.nanmean(returns, axis=0), np.nanstd(returns, axis=0)
        ax.plot(steps, mean, label=f"{label} ({returns.shape[0]} seeds)")
        ax.fill_between(steps, mean - std, mean + std, alpha=0.25)
    ax.axhline(RISE_LEVEL, color="gray", linestyle=":", linewidth=1)
    ax.set_xlabel("env steps")
    ax.set_ylabel("mean evaluation return")
    ax.set_title(title)
    ax.legend(loc="lower right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)
