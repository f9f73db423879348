"""Draw docs/figures/segments.png: the qpd and bpd segment numbering and the weights of
their main outputs, from the geometry stated in modesim/detectors/segmented.py.

    python docs/segments_figure.py
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

N = 401
x, y = np.meshgrid(np.linspace(-1.3, 1.3, N), np.linspace(-1.3, 1.3, N))
beam = np.exp(-2 * (x**2 + y**2))  # a round beam of radius 1, for orientation


def qpd_weight(output: str, angle_deg: float) -> np.ndarray:
    a = np.deg2rad(angle_deg)
    xp = x * np.cos(a) + y * np.sin(a)
    yp = -x * np.sin(a) + y * np.cos(a)
    return {"pitch": np.sign(yp), "yaw": np.sign(xp), "pringle": -np.sign(xp * yp)}[output]


def bpd_mm(r: float) -> np.ndarray:
    return np.where(np.hypot(x, y) < r, 1.0, -1.0)


def main() -> None:
    panels = [
        ("qpd angle=0: pitch", qpd_weight("pitch", 0)),
        ("qpd angle=0: yaw", qpd_weight("yaw", 0)),
        ("qpd angle=0: pringle", qpd_weight("pringle", 0)),
        ("qpd angle=45: pringle\n= sign(x² − y²)", qpd_weight("pringle", 45)),
        ("bpd: mm, r = w/√2", bpd_mm(1 / np.sqrt(2))),
    ]
    fig, axes = plt.subplots(1, len(panels), figsize=(3.0 * len(panels), 3.3))
    for ax, (title, w) in zip(axes, panels, strict=True):
        ax.imshow(
            w, extent=(-1.3, 1.3, -1.3, 1.3), origin="lower", cmap="coolwarm", vmin=-1.6, vmax=1.6
        )
        ax.contour(x, y, beam, levels=[np.exp(-2)], colors="k", linewidths=0.8, linestyles="--")
        ax.set_title(title, fontsize=10)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_xlabel("x / w")
    # segment numbers of a qpd at angle 0, and of a bpd (outer=3, angle=0)
    for (px, py), k in zip(
        [(0.6, 0.6), (-0.6, 0.6), (-0.6, -0.6), (0.6, -0.6)], "1234", strict=True
    ):
        axes[0].text(px, py, f"seg{k}", ha="center", va="center", fontsize=9)
    for k, phi in enumerate((60, 180, 300), start=1):
        t = np.deg2rad(phi)
        axes[4].text(1.0 * np.cos(t), 1.0 * np.sin(t), f"seg{k}", ha="center", fontsize=9)
    axes[4].text(0, 0, "seg0", ha="center", va="center", fontsize=9)
    axes[0].set_ylabel("y / w")
    fig.suptitle("red: +1, blue: -1; dashed: the beam radius w", fontsize=10)
    fig.tight_layout()
    out = Path(__file__).resolve().parent / "figures" / "segments.png"
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
