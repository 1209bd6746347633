#!/usr/bin/python3
"""Draw the paper's four theory panels (Mitrano, Garzo & Hrenya 2014, Figs. 2a, 2b, 3a, 3b):
L_vortex/sigma12 from the Enskog theory against m1/m2, sigma1/sigma2 and x1, for alpha = 0.9, 0.8, 0.7.

Usage: plot_theory.py [--granmix BUILD/bin/granmix] [--out out]
Each curve is one `granmix theory --sweep` call; the CSV of every curve is written beside the PNG.
"""
import argparse
import csv
import io
import os
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PANELS = [
    # name, fixed flags, swept key, range, x label, title
    ("fig2a", ["--x1", "0.1", "--size-ratio", "1", "--phi", "0.1"], "mass-ratio", "1:10:0.1",
     r"$m_1/m_2$", r"Fig. 2a: $x_1=0.1$, $\sigma_1/\sigma_2=1$, $\phi=0.1$"),
    ("fig2b", ["--x1", "0.1", "--size-ratio", "1", "--phi", "0.2"], "mass-ratio", "1:10:0.1",
     r"$m_1/m_2$", r"Fig. 2b: $x_1=0.1$, $\sigma_1/\sigma_2=1$, $\phi=0.2$"),
    ("fig3a", ["--x1", "0.5", "--mass-ratio", "2", "--phi", "0.2"], "size-ratio", "1:3:0.05",
     r"$\sigma_1/\sigma_2$", r"Fig. 3a: $x_1=0.5$, $m_1/m_2=2$, $\phi=0.2$"),
    ("fig3b", ["--x1", "0.5", "--mass-ratio", "6", "--size-ratio", "1", "--phi", "0.2"], "x1", "0.1:0.9:0.02",
     r"$x_1$", r"Fig. 3b: $m_1/m_2=6$, $\sigma_1/\sigma_2=1$, $\phi=0.2$"),
]
STYLES = {"0.9": ("tab:blue", "-"), "0.8": ("tab:red", "--"), "0.7": ("black", "-.")}


ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def sweep(granmix, flags, key, rng, alpha):
    cmd = [granmix, "theory", *flags, "--alpha", alpha, "--sweep", f"{key}={rng}"]
    try:
        r = subprocess.run(cmd, capture_output=True, text=True)
    except OSError as e:
        sys.exit(f"plot_theory: cannot run {granmix}: {e.strerror} (--granmix: the granmix binary)")
    if r.returncode != 0:
        sys.exit(f"plot_theory: {' '.join(cmd)} failed (status {r.returncode}): {r.stderr.strip()}")
    rows = list(csv.DictReader(io.StringIO(r.stdout)))
    # a program that prints no sweep (a wrong --granmix) would give empty plots
    if not rows or key not in rows[0] or "L_vortex_over_sigma12" not in rows[0]:
        sys.exit(f"plot_theory: {' '.join(cmd)} printed no sweep CSV (is --granmix the granmix binary?)")
    return r.stdout, [float(x[key]) for x in rows], [float(x["L_vortex_over_sigma12"]) for x in rows]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--granmix", default=os.path.join(ROOT, "build", "bin", "granmix"),
                    help="the granmix binary (default: this checkout's build/bin/granmix)")
    ap.add_argument("--out", default="out")
    args = ap.parse_args()
    try:
        os.makedirs(args.out, exist_ok=True)
        open(os.path.join(args.out, ".plot_theory_write_test"), "w").close()
        os.remove(os.path.join(args.out, ".plot_theory_write_test"))
    except OSError as e:
        sys.exit(f"plot_theory: --out {args.out}: cannot write there ({e.strerror})")
    for name, flags, key, rng, xlabel, title in PANELS:
        fig, ax = plt.subplots(figsize=(4.5, 3.6))
        for alpha in ("0.9", "0.8", "0.7"):
            text, xs, ls = sweep(args.granmix, flags, key, rng, alpha)
            with open(os.path.join(args.out, f"{name}_alpha{alpha}_theory.csv"), "w") as f:
                f.write(text)
            color, style = STYLES[alpha]
            ax.plot(xs, ls, style, color=color, label=rf"$\alpha={alpha}$")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(r"$L_\mathrm{vortex}/\sigma_{12}$")
        ax.set_title(title, fontsize=9)
        ax.legend(frameon=False)
        fig.tight_layout()
        path = os.path.join(args.out, f"{name}_theory.png")
        fig.savefig(path, dpi=130)
        plt.close(fig)
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
