"""The cumulative angular momentum that turbulence kicks add to the rotating disk,
from the CSV of bench/turbulence/disk_angular_momentum:

    build/generic/bench/turbulence/disk_angular_momentum 200 disk.csv
    /usr/bin/python3 bench/turbulence/plot_disk_angular_momentum.py disk.csv disk.png

Left: the four modes; right: without the plain exact mode, whose drag is ~1000x the others."""
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

LABELS = {"exact": "exact", "exact_mean_removal": "exact + cube mean removal", "unbiased": "unbiased",
          "unbiased_mean_removal": "unbiased + cube mean removal"}

COLORS = dict(zip(LABELS, ("C0", "C1", "C2", "C3")))


def main(csv, png):
    data = np.genfromtxt(csv, delimiter=",", names=True, skip_header=1)  # line 1: a comment
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, names in ((axes[0], list(LABELS)), (axes[1], list(LABELS)[1:])):
        for name in names:
            ax.plot(data["injection"], data[name], label=LABELS[name], color=COLORS[name])
        ax.axhline(0, color="0.6", lw=0.8)
        ax.set_xlabel("injection")
        ax.set_ylabel(r"cumulative $\Delta L_z / L_z$")
        ax.legend(fontsize=8)
    axes[0].set_title("20000 particles, 8-pc cubes, $\\Delta E_{in} = 10^{-8}$ KE, F = 1")
    axes[1].set_title("without the plain exact mode")
    fig.tight_layout()
    fig.savefig(png, dpi=110)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
