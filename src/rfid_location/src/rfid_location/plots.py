"""PNG figures (matplotlib, Agg backend): error histograms with the cumulative curve (Fig. 6.17), dendrograms
(Fig. 6.6), identification streams per antenna (Appendix A) and detection-model slices (Fig. 6.16)."""
from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from scipy.cluster import hierarchy


def _save(fig, path):
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    tmp = path + ".part.png"
    fig.savefig(tmp, dpi=110, bbox_inches="tight")
    plt.close(fig)
    os.replace(tmp, path)
    return path


def error_histograms(panels, path, bins=30, max_error_m=None):
    """panels: list of (title, errors [m]); one histogram per panel, mean as a red dashed line and the
    cumulative share in blue on a second axis (as Fig. 6.17)."""
    n = len(panels)
    cols = min(3, n)
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.2 * rows), squeeze=False)
    top = max_error_m or max([np.nanmax(e) for _, e in panels if len(e)] + [1.0])
    for ax, (title, err) in zip(axes.ravel(), panels):
        err = np.asarray(err)[np.isfinite(err)]
        ax.hist(err, bins=bins, range=(0, top), color="0.6")
        if len(err):
            ax.axvline(err.mean(), color="red", ls="--", label=f"mean {err.mean():.2f} m")
            ax2 = ax.twinx()
            xs = np.sort(err)
            ax2.plot(xs, np.arange(1, len(xs) + 1) / len(xs), color="blue")
            ax2.set_ylim(0, 1.02)
            ax2.set_ylabel("cumulative share")
            ax.legend(loc="center right", fontsize=7)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("3D error [m]")
        ax.set_ylabel("items")
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    fig.tight_layout()
    return _save(fig, path)


def dendrogram(Z, labels, classes, k, path, title=""):
    """Dendrogram cut at k clusters (as Fig. 6.6); leaf labels carry the true class (block)."""
    fig, ax = plt.subplots(figsize=(max(8, len(labels) * 0.12), 4.5))
    thr = Z[-(k - 1), 2] if k > 1 and len(Z) >= k - 1 else None
    hierarchy.dendrogram(Z, ax=ax, labels=[f"{c}" for c in classes], color_threshold=thr,
                         leaf_font_size=6 if len(labels) < 120 else 3)
    if thr is not None:
        ax.axhline(thr, color="red", ls="--")
    ax.set_ylabel("distance")
    ax.set_title(title)
    return _save(fig, path)


def streams(reads, epcs, classes, antennas, path, bin_width_s=1.0):
    """Identification streams per antenna (Appendix A): one row per item, a dot per read, colour = block."""
    fig, axes = plt.subplots(len(antennas), 1, figsize=(10, 2.4 * len(antennas)), squeeze=False, sharex=True)
    uniq = sorted(set(classes))
    cmap = plt.get_cmap("tab10")
    t0 = reads.stamp.min()
    order = np.argsort(classes, kind="stable")
    for ax, ant in zip(axes.ravel(), antennas):
        for row, i in enumerate(order):
            m = (reads.epc == epcs[i]) & (reads.antenna == ant)
            ax.plot(np.floor((reads.stamp[m] - t0) / bin_width_s) * bin_width_s, np.full(m.sum(), row), "|",
                    color=cmap(uniq.index(classes[i]) % 10), ms=4)
        ax.set_ylabel(f"{ant}\nitem")
    axes.ravel()[-1].set_xlabel(f"time [s] (bins of {bin_width_s} s)")
    return _save(fig, path)


def model_slices(model, antenna, z_m, path):
    """Detection model slices at relative height z (as Fig. 6.16): samples and imputed mean RSSI."""
    a = model.antennas.index(antenna)
    g = model.grid
    kz = int(np.clip(np.floor((z_m - g.lo[2]) / g.resolution), 0, g.shape[2] - 1))
    xs, ys = g.centres(0), g.centres(1)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    cnt = model.count[a][:, :, kz]
    axes[0].imshow(cnt.T, origin="lower", extent=(xs[0], xs[-1], ys[0], ys[-1]), cmap="Greys")
    axes[0].set_title(f"{antenna}: reads per voxel, z = {g.lo[2] + (kz + 0.5) * g.resolution:.2f} m")
    mean = np.where(model.informed[a][:, :, kz], model.mean[a][:, :, kz], np.nan)
    im = axes[1].imshow(mean.T, origin="lower", extent=(xs[0], xs[-1], ys[0], ys[-1]), cmap="viridis")
    k, d = model.imputed_with
    axes[1].set_title(f"imputed mean RSSI (K={k}, Dmax={d:.2f} m)")
    fig.colorbar(im, ax=axes[1], label="dBm")
    for ax in axes:
        ax.set_xlabel("x along boresight [m]")
        ax.set_ylabel("y [m]")
    return _save(fig, path)
