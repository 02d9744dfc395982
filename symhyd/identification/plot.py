"""Measured versus fitted outputs (matplotlib, Agg)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from symhyd.errors import ParameterError

__all__ = ["plot_fit", "DISPLAY_UNITS"]

#: Display unit and factor from SI per output.
DISPLAY_UNITS = {
    "s": ("mm", 1e3),
    "p_plus": ("MPa", 1e-6),
    "p_minus": ("MPa", 1e-6),
    "f": ("kN", 1e-3),
}
_QUANTITY = {
    "s": "displacement $s$",
    "p_plus": "cap pressure $p_+$",
    "p_minus": "rod pressure $p_-$",
    "f": "driving force $f$",
}


def plot_fit(result, path, *, dpi: int = 120) -> Path:
    """Write a PNG/PDF with one panel per output (measured dots, fitted line) plus the input.

    Parameters
    ----------
    result : IdentificationResult
    path : path-like
        Output file (.png or .pdf).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    if path.suffix.lower() not in (".png", ".pdf"):
        raise ParameterError(f"plot file {str(path)!r}: the suffix must be .png or .pdf")
    outs = result.outputs
    n = len(outs) + 1
    fig, axes = plt.subplots(n, 1, figsize=(8, 1.9 * n + 0.6), sharex=True)
    axes = np.atleast_1d(axes)
    t = result.t
    for ax, (i, k) in zip(axes, enumerate(outs), strict=False):
        unit, fac = DISPLAY_UNITS.get(k, (result.residuals[k].unit, 1.0))
        ax.plot(t, result.y_measured[:, i] * fac, ".", ms=2, color="tab:red", label="measured")
        ax.plot(t, result.y_fitted[:, i] * fac, "-", lw=1.0, color="k", label="fitted model")
        r = result.residuals[k]
        ax.set_ylabel(f"{_QUANTITY.get(k, k)} [{unit}]")
        ax.text(
            0.01,
            0.95,
            f"FIT {r.fit_percent:.1f} %, RMS residual {r.rms * fac:.3g} {unit}",
            transform=ax.transAxes,
            va="top",
            fontsize=8,
        )
        ax.grid(alpha=0.3)
    axes[0].legend(loc="lower right", fontsize=8)
    axes[-1].plot(t, result.u * 1e3, "-", lw=0.8, color="tab:blue")
    axes[-1].set_ylabel("spool displacement $u$ [mm]")
    axes[-1].set_xlabel("time $t$ [s]")
    axes[-1].grid(alpha=0.3)
    g = result.groups
    title = "Measured vs fitted: " + ", ".join(
        f"{k} = {e.value:.4g}" for k, e in g.items() if e.value is not None
    )
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
