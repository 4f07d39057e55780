"""Learning-curve figures (matplotlib, PNG, no display needed): the run folder's
learning_curve.png and the study's Fig. 3 panels."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from mjx_quad.run.curves import RISE_LEVEL  # noqa: E402


def _draw_curves(ax, curves: dict, title: str) -> None:
    """Mean +- std over seeds per label on one axis, with the rise level dotted."""
    for label, (steps, returns) in curves.items():
        returns = np.atleast_2d(np.asarray(returns, dtype=float))
        mean, std = np.nanmean(returns, axis=0), np.nanstd(returns, axis=0)
        ax.plot(steps, mean, label=f"{label} ({returns.shape[0]} seeds)")
        ax.fill_between(steps, mean - std, mean + std, alpha=0.25)
    ax.axhline(RISE_LEVEL, color="gray", linestyle=":", linewidth=1)
    ax.set_xlabel("env steps")
    ax.set_title(title)
    ax.legend(loc="lower right")
    ax.grid(alpha=0.3)


def learning_curves(curves: dict, path: str | Path, title: str = "") -> Path:
    """Mean +- std over seeds of evaluation return vs env steps, one line per entry.

    `curves` maps a label to (steps (n,), returns (seeds, n)); NaN points are skipped.
    """
    fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
    _draw_curves(ax, curves, title)
    ax.set_ylabel("mean evaluation return")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)


def learning_curve_panels(panels: dict, path: str | Path) -> Path:
    """Side-by-side learning curves (the paper's Fig. 3 a/b): panel title -> `learning_curves`
    input (label -> (steps, returns (seeds, n)))."""
    fig, axes = plt.subplots(1, len(panels), figsize=(6 * len(panels), 4), dpi=120, sharey=True)
    for ax, (title, curves) in zip(np.atleast_1d(axes), panels.items(), strict=True):
        _draw_curves(ax, curves, title)
    np.atleast_1d(axes)[0].set_ylabel("mean evaluation return")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)
