#!/usr/bin/env python3
"""Plots over frames for `vdb_photon compare` (docs/compare.md).

Usage: compare_plots.py FRAMES.csv OUTDIR

Reads the per-frame CSV that `vdb_photon compare -o OUTDIR` writes (one row per frame, columns
GRID.METRIC and image.METRIC) and draws one PNG per metric, one line per grid:
  plot_rms.png, plot_max_abs.png, plot_l1.png      B - A over the union of active voxels,
                                                   one panel per grid
  plot_mass.png                                    mass of A (solid) and B (dashed) per grid
  plot_mass_ratio.png                              mass B / A
  plot_image.png                                   relMSE and pixels over the threshold (--scene)
Prints "wrote PATH" for each file. Exit 3 with one line when matplotlib is missing
(Debian: apt-get install python3-matplotlib), 2 on bad usage or an unreadable CSV.
Each PNG is written to a temporary file and renamed, so a failure leaves no partial file.
"""
import csv
import os
import sys


def main(argv):
    if len(argv) != 3:
        print("usage: compare_plots.py FRAMES.csv OUTDIR", file=sys.stderr)
        return 2
    csv_path, out_dir = argv[1], argv[2]
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.ticker import MaxNLocator
    except ImportError:
        print("python3-matplotlib is not installed (apt-get install python3-matplotlib); "
              "frames.csv has the numbers")
        return 3

    try:
        with open(csv_path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        print(f"{csv_path}: cannot read: {e.strerror}")
        return 2
    rows = [r for r in rows if r.get("frame", "") != ""]
    if len(rows) < 2:
        print(f"{csv_path}: fewer than two frames, nothing to plot")
        return 0
    frames = [int(r["frame"]) for r in rows]
    columns = list(rows[0].keys())
    grids = []
    for c in columns:
        if "." in c and not c.startswith("image."):
            g = c.rsplit(".", 1)[0]
            if g not in grids:
                grids.append(g)

    def series(column):
        """(frames, values) where the column has a value."""
        xs, ys = [], []
        for fr, r in zip(frames, rows):
            v = r.get(column, "")
            if v != "":
                xs.append(fr)
                ys.append(float(v))
        return xs, ys

    def save(fig, name):
        for ax in fig.axes:
            ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        path = os.path.join(out_dir, name)
        tmp = os.path.join(out_dir, f".{name}.tmp-{os.getpid()}.png")
        try:
            fig.savefig(tmp, dpi=100)
            os.replace(tmp, path)
        finally:
            plt.close(fig)
            if os.path.exists(tmp):
                os.remove(tmp)
        print(f"wrote {path}")

    def plot(metric, title, ylabel, name):
        """One panel per grid, each on its own scale (velocity is not on density's)."""
        lines = [(g, *series(f"{g}.{metric}")) for g in grids]
        lines = [(g, xs, ys) for g, xs, ys in lines if xs]
        if not lines:
            return
        fig, axes = plt.subplots(len(lines), 1, sharex=True, squeeze=False,
                                 figsize=(8, 1.2 + 1.6 * len(lines)))
        for i, (ax, (g, xs, ys)) in enumerate(zip(axes[:, 0], lines)):
            ax.plot(xs, ys, marker="o", color=f"C{i % 10}")
            ax.set_ylabel(g)
            ax.grid(True, alpha=0.3)
        axes[0, 0].set_title(f"{title} ({ylabel})")
        axes[-1, 0].set_xlabel("frame")
        fig.tight_layout()
        save(fig, name)

    plot("rms", "RMS of B - A over the union of active voxels", "RMS", "plot_rms.png")
    plot("max_abs", "Largest |B - A|", "max |B - A|", "plot_max_abs.png")
    plot("l1", "Mean |B - A| over the union of active voxels", "L1", "plot_l1.png")
    plot("mass_ratio", "Mass B / A (sum x voxel volume)", "mass B / A", "plot_mass_ratio.png")

    # Mass of A and B on one plot: where the two runs part.
    fig, ax = plt.subplots(figsize=(8, 4.5))
    drawn = False
    for i, g in enumerate(grids):
        colour = f"C{i % 10}"
        for side, style in (("a", "-"), ("b", "--")):
            xs, ys = series(f"{g}.mass_{side}")
            if xs:
                ax.plot(xs, ys, style, color=colour, marker="o", label=f"{g} {side.upper()}")
                drawn = True
    if drawn:
        ax.set_title("Mass per grid: A solid, B dashed")
        ax.set_xlabel("frame")
        ax.set_ylabel("mass (sum x voxel volume)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
        fig.tight_layout()
        save(fig, "plot_mass.png")
    else:
        plt.close(fig)

    # The renders, when there are any.
    xs, rel = series("image.relmse")
    if xs:
        fig, ax = plt.subplots(figsize=(8, 4.5))
        ax.plot(xs, rel, marker="o", color="C0", label="relMSE")
        ax.set_xlabel("frame")
        ax.set_ylabel("relMSE", color="C0")
        ax.grid(True, alpha=0.3)
        ox, over = series("image.over_threshold")
        if ox:
            ax2 = ax.twinx()
            ax2.plot(ox, [100 * v for v in over], marker="s", color="C3", label="pixels over")
            ax2.set_ylabel("pixels over the threshold (%)", color="C3")
        ax.set_title("Renders: B against A")
        fig.tight_layout()
        save(fig, "plot_image.png")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
