#!/usr/bin/env python3
"""A model of strong scaling from the communication counts of bench/comm/run.py.

    /usr/bin/python3 bench/comm/scaling_model.py comm.json [--alpha 2e-6] [--beta 2e9]
        [--ranks 64,128,256,512,1024] [--particles 1e6,1e7] [--markdown]

Per step, on P ranks of N particles (one rank per core):

    T(P) = T_1(N) / P x B(P) + sum over phases [ R(P) / beta + M(P) alpha ]

- T_1(N): the seconds per step of the one-rank run (cpu.txt), x N / N_run for other N (the
  tree's log N adds little: the gravity walk's cost per particle grows by ~1/6 from 1e6 to
  1e7, left out);
- B(P): the work-load balance, the time shares of gravity and SPH on one rank weighting
  timings.txt's two balances (gravity interactions, SPH pairs: the largest rank over the mean),
  extrapolated as B - 1 = c P^x fitted to the measured rank counts;
- R(P): the bytes the busiest rank receives per step in the phase, fitted by non-negative
  least squares as a (N/P)^(2/3) + c N + b P: a surface term (the halo, the imported tree, the
  particles crossing domain boundaries), a term of all-gathers of summaries per group of
  particles, which every rank receives whole whatever P (the halo's patch boxes), and one of
  all-gathers of a fixed size per rank (the tree's top pieces, the domain's key ranges); for
  another N the surface term scales as N^(2/3), the second as N, the third is kept;
- M(P): the busiest rank's messages, fitted as m + n P + l log2 P: the non-empty parts of its
  all-to-alls and all-gathers, and ceil(log2 P) for each reduction or broadcast (the rounds of
  its tree), as bench/comm/comm_count.c counts them; so M alpha is also the collectives' latency;
- C: collective calls per step (printed, not a term of its own: their latency is in M);
- alpha (s per message) and beta (bytes per s into one rank) describe the network.

Efficiency E(P) = T_1 / (P T(P)). The fits are checked against the measured counts (their
largest relative residual is printed).
"""
import argparse
import json
import math
import sys

import numpy as np
from scipy.optimize import nnls

PHASES = ("domain", "halo", "tree", "pm", "sources", "other")


def fit_nonneg(columns, y):
    coef, _ = nnls(np.column_stack(columns), np.asarray(y, dtype=float))
    return coef


class Model:
    def __init__(self, data, alpha, beta):
        runs = {r["ranks"]: r for r in data["runs"]}
        if 1 not in runs:
            sys.exit("the counts need a one-rank run (T_1)")
        self.multi = sorted(p for p in runs if p > 1)
        if len(self.multi) < 2:
            sys.exit("the counts need at least two rank counts above 1 to fit")
        self.alpha, self.beta = alpha, beta
        one = runs[1]["seconds_per_step"]
        self.t1 = one["total"]
        self.n_run = 1e6 * data["scale"]
        grav, sph = one["gravity"], one["hydro"]
        share = grav / (grav + sph) if grav + sph > 0 else 0.5
        P = np.array(self.multi, dtype=float)
        balance = np.array([share * runs[p]["work_balance"]["gravity"] + (1 - share) * runs[p]["work_balance"]["sph"]
                            for p in self.multi])
        excess = np.maximum(balance - 1, 1e-6)
        self.bal_x, logc = np.polyfit(np.log(P), np.log(excess), 1)
        self.bal_x = max(self.bal_x, 0.0)
        self.bal_c = math.exp(np.mean(np.log(excess) - self.bal_x * np.log(P)))
        self.measured_balance = dict(zip(self.multi, balance))
        self.fits, self.residual = {}, 0.0
        for ph in PHASES:
            R = [runs[p]["phases"][ph]["received_max"] for p in self.multi]
            M = [runs[p]["phases"][ph]["messages_max"] for p in self.multi]
            C = np.mean([runs[p]["phases"][ph]["calls_max"] for p in self.multi])
            surface = (self.n_run / P) ** (2 / 3)
            a, c, b = fit_nonneg([surface, np.full_like(P, self.n_run), P], R)
            m, n, l = fit_nonneg([np.ones_like(P), P, np.log2(P)], M)
            self.fits[ph] = (a, c, b, m, n, l, C)
            for p, r in zip(self.multi, R):
                if r > 1e4:  # residuals of the phases that move data
                    self.residual = max(self.residual, abs(self.received(ph, p, self.n_run) - r) / r)
        self.runs = runs

    def received(self, ph, p, n):
        a, c, b, *_ = self.fits[ph]
        return a * (n / p) ** (2 / 3) + c * n + b * p

    def balance(self, p):
        return 1 + self.bal_c * p ** self.bal_x if p > 1 else 1.0

    def comm_seconds(self, p, n):
        if p == 1:
            return 0.0
        t = 0.0
        for ph in PHASES:
            m, nn, l, _ = self.fits[ph][3:]
            t += self.received(ph, p, n) / self.beta + (m + nn * p + l * math.log2(p)) * self.alpha
        return t

    def step(self, p, n):
        compute = self.t1 * n / self.n_run / p * self.balance(p)
        comm = self.comm_seconds(p, n)
        return compute, comm, self.t1 * n / self.n_run / (p * (compute + comm))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("counts", help="the JSON file of bench/comm/run.py")
    ap.add_argument("--alpha", type=float, default=2e-6, help="s per message (default: an InfiniBand-class 2 us)")
    ap.add_argument("--beta", type=float, default=2e9,
                    help="bytes/s into one rank (default 2e9: a 200 Gb/s node link shared by 12 ranks)")
    ap.add_argument("--ranks", default="64,128,256,512,1024")
    ap.add_argument("--particles", default="1e6,1e7")
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args()
    with open(args.counts) as f:
        data = json.load(f)
    model = Model(data, args.alpha, args.beta)
    print(f"T_1 = {model.t1:.3g} s/step at N = {model.n_run:.3g} (one rank); balance B - 1 = "
          f"{model.bal_c:.3g} P^{model.bal_x:.2f}; largest residual of the byte fits {100 * model.residual:.1f}%")
    print(f"network: alpha {args.alpha:g} s, beta {args.beta:g} B/s per rank")
    for ph in PHASES:
        a, c, b, m, n, l, C = model.fits[ph]
        if a or b or c or C:
            print(f"  {ph:8s} R = {a:.3g} (N/P)^(2/3) + {c:.3g} N + {b:.3g} P bytes; "
                  f"M = {m:.3g} + {n:.3g} P + {l:.3g} log2 P messages; {C:.3g} calls")
    head = ["N", "P", "measured B", "model B", "received MB (busiest rank)", "compute s", "comm s", "efficiency"]
    print(("|" + "|".join(head) + "|") if args.markdown else "  ".join(f"{h:>12s}" for h in head))
    if args.markdown:
        print("|" + "|".join(["---"] * len(head)) + "|")
    ranks = sorted(set(model.multi) | {int(x) for x in args.ranks.split(",")})
    for n in (float(x) for x in args.particles.split(",")):
        for p in ranks:
            compute, comm, eff = model.step(p, n)
            recv = sum(model.received(ph, p, n) for ph in PHASES) / 1e6
            meas = model.measured_balance.get(p) if n == model.n_run else None
            row = [f"{n:.0e}", str(p), f"{meas:.3f}" if meas else "-", f"{model.balance(p):.3f}", f"{recv:.3g}",
                   f"{compute:.3g}", f"{comm:.3g}", f"{100 * eff:.1f}%"]
            print(("|" + "|".join(row) + "|") if args.markdown else "  ".join(f"{c:>12s}" for c in row))


if __name__ == "__main__":
    main()
