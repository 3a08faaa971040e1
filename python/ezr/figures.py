"""Figures like the paper's Fig. 5-9 for the paper's jump and a run.

Usage: ``python -m ezr.figures OUTDIR`` (needs matplotlib: ``pip install .[plot]``).
Writes ``jump_grf_com_z.png`` (Fig. 8), ``jump_zmp.png`` (Fig. 9), ``run_com.png`` (Fig. 6),
``run_zmp.png`` (Fig. 7) and ``run_grf.png`` (Fig. 5a) into OUTDIR.
"""

from __future__ import annotations

import argparse
import pathlib
import sys

import numpy as np

import ezr

#: The example robot: 60 kg, unsymmetric inertia about the CoM (kg·m², URDF convention).
DEFAULT_INERTIA = [[5.2, -0.35, 0.42], [-0.35, 4.9, -0.28], [0.42, -0.28, 1.1]]


def _shade_flights(ax, t, phase):
    flight = phase == ezr.FLIGHT
    edges = np.flatnonzero(np.diff(np.r_[0, flight.astype(int), 0]))
    for a, b in zip(edges[::2], edges[1::2]):
        ax.axvspan(t[a], t[min(b, len(t) - 1)], color="0.88", lw=0, zorder=0)


def _support_frame_zmp(g):
    """ZMP in each stance foot's sole frame, NaN in flight (for plotting gaps)."""
    z = g.zmp.copy()
    z[g.phase == ezr.FLIGHT] = np.nan
    return z


def jump_figures(body, out: pathlib.Path, plt) -> list[pathlib.Path]:
    j = ezr.plan_jump(body)
    files = []
    fig, (a, b) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    _shade_flights(a, j.t, j.phase)
    a.plot(j.t, j.grf_z, color="tab:red")
    a.set_ylabel("vertical GRF m(z̈+g) [N]")
    a.set_title("One-legged jumping: T_f = 0.12 s, T_s = 0.75 s (flights shaded)")
    _shade_flights(b, j.t, j.phase)
    b.plot(j.t, j.com[:, 2], color="tab:blue")
    b.set_ylabel("CoM z [m]")
    b.set_xlabel("time [s]")
    for ax in (a, b):
        ax.grid(alpha=0.3)
    files.append(out / "jump_grf_com_z.png")
    fig.tight_layout()
    fig.savefig(files[-1], dpi=120)
    plt.close(fig)

    x0, x1, y0, y1 = ezr.default_sole()
    z = _support_frame_zmp(j)
    fig, axes = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for ax, k, lo, hi, name in [(axes[0], 0, x0, x1, "x"), (axes[1], 1, y0, y1, "y")]:
        _shade_flights(ax, j.t, j.phase)
        ax.plot(j.t, z[:, k], color="tab:green", label=f"ZMP {name} reference")
        ax.axhline(lo, color="k", ls=":", label="support polygon")
        ax.axhline(hi, color="k", ls=":")
        ax.set_ylabel(f"ZMP {name} [m]")
        ax.set_ylim(1.3 * lo, 1.3 * hi)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[0].set_title("One-legged jumping: ZMP in the sole frame (undefined in flight)")
    axes[1].set_xlabel("time [s]")
    files.append(out / "jump_zmp.png")
    fig.tight_layout()
    fig.savefig(files[-1], dpi=120)
    plt.close(fig)
    return files


def run_figures(body, out: pathlib.Path, plt) -> list[pathlib.Path]:
    r = ezr.plan_run(body)
    files = []
    fig, (a, b) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for ax, k, name in [(a, 1, "y"), (b, 2, "z")]:
        _shade_flights(ax, r.t, r.phase)
        ax.plot(r.t, r.com[:, k], color="tab:blue", label=f"CoM {name}")
        ax.set_ylabel(f"CoM {name} [m]")
        ax.grid(alpha=0.3)
    a.plot(r.t, r.foot_left[:, 1], color="tab:green", lw=0.8, label="left foot y")
    a.plot(r.t, r.foot_right[:, 1], color="tab:red", lw=0.8, label="right foot y")
    a.legend(loc="upper right", fontsize=8)
    a.set_title(f"Running: 10 strides of 0.30 m, {r.report['speed_mps']:.2f} m/s (flights shaded)")
    b.set_xlabel("time [s]")
    files.append(out / "run_com.png")
    fig.tight_layout()
    fig.savefig(files[-1], dpi=120)
    plt.close(fig)

    x0, x1, y0, y1 = ezr.default_sole()
    z = _support_frame_zmp(r)
    fig, axes = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for f, color, name in [(ezr.RIGHT, "tab:red", "right"), (ezr.LEFT, "tab:green", "left")]:
        zf = np.where((r.support_foot == f)[:, None], z, np.nan)
        axes[0].plot(r.t, zf[:, 0], color=color, label=f"{name} foot")
        axes[1].plot(r.t, zf[:, 1], color=color, label=f"{name} foot")
    for ax, lo, hi in [(axes[0], x0, x1), (axes[1], min(y0, -y1), max(y1, -y0))]:
        _shade_flights(ax, r.t, r.phase)
        ax.axhline(lo, color="k", ls=":", label="support polygon")
        ax.axhline(hi, color="k", ls=":")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("ZMP x, sole frame [m]")
    axes[1].set_ylabel("ZMP y, sole frame [m]")
    axes[0].legend(loc="upper right", fontsize=8)
    axes[0].set_title("Running: ZMP reference in each stance sole's frame")
    axes[1].set_xlabel("time [s]")
    files.append(out / "run_zmp.png")
    fig.tight_layout()
    fig.savefig(files[-1], dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 3.5))
    _shade_flights(ax, r.t, r.phase)
    for f, color, name in [(ezr.RIGHT, "tab:red", "right leg"), (ezr.LEFT, "tab:green", "left leg")]:
        ax.plot(r.t, np.where(r.support_foot == f, r.grf_z, 0.0), color=color, label=name)
    ax.set_ylabel("vertical GRF [N]")
    ax.set_xlabel("time [s]")
    ax.set_title("Running: planned vertical GRF per leg (zero in the shaded flights)")
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    files.append(out / "run_grf.png")
    fig.tight_layout()
    fig.savefig(files[-1], dpi=120)
    plt.close(fig)
    return files


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m ezr.figures", description=__doc__.splitlines()[0])
    p.add_argument("outdir", type=pathlib.Path, help="directory for the PNG files (created)")
    args = p.parse_args(argv)
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("ezr.figures needs matplotlib: pip install '.[plot]'", file=sys.stderr)
        return 2
    args.outdir.mkdir(parents=True, exist_ok=True)
    body = ezr.RigidBody(60.0, DEFAULT_INERTIA)
    for f in jump_figures(body, args.outdir, plt) + run_figures(body, args.outdir, plt):
        print(f)
    return 0


if __name__ == "__main__":
    sys.exit(main())
