#!/usr/bin/env python3
"""Thermal, kinetic, potential and total energy against time from a run's energy.txt
(docs/formats.md: column 1 time, 2 thermal, 3 potential, 4 kinetic), as a PNG, with the
largest relative change of the total printed and in the title.

    /usr/bin/python3 bench/hydro/plot_energy.py output-evrard/energy.txt -o evrard_energy.png
"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))


def energies(path):
    """(time, thermal, kinetic, potential, total) columns of an energy.txt."""
    e = np.loadtxt(path, ndmin=2)
    t, thermal, potential, kinetic = e[:, 0], e[:, 1], e[:, 2], e[:, 3]
    return t, thermal, kinetic, potential, thermal + kinetic + potential


def relative_change(total):
    """max |E(t) - E(0)| / |E(0)|."""
    return float(np.max(np.abs(total - total[0])) / abs(total[0]))


def plot(path, png, title=None):
    from analysis.common import pyplot

    plt = pyplot()
    t, thermal, kinetic, potential, total = energies(path)
    change = relative_change(total)
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    ax.plot(t, thermal, label="thermal")
    ax.plot(t, kinetic, label="kinetic")
    ax.plot(t, potential, label="potential")
    ax.plot(t, total, "k", label="total")
    ax.set_xlabel("time")
    ax.set_ylabel("energy")
    ax.axhline(0, color="0.8", lw=0.5)
    ax.legend(loc="best")
    ax.set_title(f"{title or path}: max |dE/E| = {change:.2%}", fontsize=9)
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    plt.close(fig)
    return change


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("energy", help="energy.txt of a run")
    ap.add_argument("-o", "--output", required=True, help="PNG to write")
    ap.add_argument("--title", help="plot title (default: the file name)")
    a = ap.parse_args(argv)
    change = plot(a.energy, a.output, a.title)
    print(f"{a.output}: total energy max relative change {change:.4%}")


if __name__ == "__main__":
    main()
