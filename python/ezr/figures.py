"""Figures like the paper's Fig. 5-9 for the paper's jump and a run.

Usage: ``python -m ezr.figures OUTDIR [--log FILE.mcap | --simulate]`` (needs matplotlib:
``pip install .[plot]``; logs need ``mcap``). Writes ``jump_grf_com_z.png`` (Fig. 8),
``jump_zmp.png`` (Fig. 9), ``run_com.png`` (Fig. 6), ``run_zmp.png`` (Fig. 7) and
``run_grf.png`` (Fig. 5a) into OUTDIR; with a simulation log also ``sim_grf_torso.png``,
``sim_com.png`` and ``sim_zmp.png``; with ``--animate`` also ``animation.gif`` (the robot
in side and front views from the log's transforms, with the planned and measured CoM and
ZMP) and ``animation_frame.png`` (its frame in the middle of the first flight).

Exit status 0, or 2 with a one-line message naming the path when OUTDIR is not a directory
or cannot be created, or the log is missing, unreadable or not an MCAP file (checked before
anything is computed).
"""

from __future__ import annotations

import argparse
import pathlib
import sys

import numpy as np

import ezr

#: The example robot: 60 kg, unsymmetric inertia about the CoM (kg·m², URDF convention).
DEFAULT_INERTIA = [[5.2, -0.35, 0.42], [-0.35, 4.9, -0.28], [0.42, -0.28, 1.1]]


def _save(fig, path: pathlib.Path, plt) -> pathlib.Path:
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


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
    files.append(_save(fig, out / "jump_grf_com_z.png", plt))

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
    files.append(_save(fig, out / "jump_zmp.png", plt))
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
    files.append(_save(fig, out / "run_com.png", plt))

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
    files.append(_save(fig, out / "run_zmp.png", plt))

    fig, ax = plt.subplots(figsize=(7, 3.5))
    _shade_flights(ax, r.t, r.phase)
    for f, color, name in [(ezr.RIGHT, "tab:red", "right leg"), (ezr.LEFT, "tab:green", "left leg")]:
        ax.plot(r.t, np.where(r.support_foot == f, r.grf_z, 0.0), color=color, label=name)
    ax.set_ylabel("vertical GRF [N]")
    ax.set_xlabel("time [s]")
    ax.set_title("Running: planned vertical GRF per leg (zero in the shaded flights)")
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    files.append(_save(fig, out / "run_grf.png", plt))
    return files


#: The first bytes of every MCAP file.
MCAP_MAGIC = b"\x89MCAP0\r\n"


class _UsageError(Exception):
    """A bad path given on the command line: the message names it."""


def _check_outdir(outdir: pathlib.Path) -> None:
    if outdir.exists() and not outdir.is_dir():
        raise _UsageError(f"OUTDIR {outdir}: exists and is not a directory")
    try:
        outdir.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise _UsageError(f"OUTDIR {outdir}: cannot create it ({e.strerror or e})") from None


def _topics_problem(topics: set[str]) -> str | None:
    """Why a log with these topics cannot make the simulation figures (None: it can)."""
    if "/ezr/rt/plan" not in topics:
        return "no /ezr/rt/plan topic: not an EZR log"
    if "/ezr/truth" not in topics:
        return (
            "an ezr-rt loop recording, without /ezr/truth (the measured CoM, ZMP and ground "
            "force a simulation knows): the simulation figures need a simulation log "
            "(ezr-sim --out, ezr.simulate(log=...))"
        )
    return None


def _check_log(log: pathlib.Path) -> None:
    if not log.exists():
        raise _UsageError(f"--log {log}: no such file")
    if log.is_dir():
        raise _UsageError(f"--log {log}: is a directory, not an MCAP file")
    try:
        with open(log, "rb") as f:
            head = f.read(len(MCAP_MAGIC))
    except OSError as e:
        raise _UsageError(f"--log {log}: cannot read it ({e.strerror or e})") from None
    if head != MCAP_MAGIC:
        raise _UsageError(f"--log {log}: not an MCAP file (expected an ezr-sim log)")
    try:
        from mcap.exceptions import McapError
        from mcap.reader import make_reader
    except ImportError:
        return  # said when the log is plotted
    # Read it through once: a truncated or damaged file is refused now, not after the plots,
    # and so is a log without the simulation's truth (an ezr-rt loop recording).
    topics = set()
    try:
        with open(log, "rb") as f:
            for _schema, channel, _message in make_reader(f).iter_messages():
                topics.add(channel.topic)
    except (OSError, EOFError, McapError) as e:
        raise _UsageError(f"--log {log}: not a readable MCAP file ({e})") from None
    problem = _topics_problem(topics)
    if problem:
        raise _UsageError(f"--log {log}: {problem}")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m ezr.figures", description=__doc__.splitlines()[0])
    p.add_argument("outdir", type=pathlib.Path, help="directory for the PNG files (created)")
    p.add_argument("--log", type=pathlib.Path, help="also plot this ezr-sim MCAP log (needs mcap)")
    p.add_argument("--simulate", action="store_true", help="run ezr.simulate('jump'), log it to OUTDIR/sim_jump.mcap and plot it")
    p.add_argument("--animate", action="store_true", help="with --log or --simulate: also write OUTDIR/animation.gif (side and front views) and OUTDIR/animation_frame.png")
    p.add_argument("--fps", type=float, default=25.0, help="frames per second of the animation (default 25)")
    args = p.parse_args(argv)
    # The paths first: a bad one is reported before minutes of planning and plotting.
    try:
        _check_outdir(args.outdir)
        if args.log is not None:
            _check_log(args.log)
        if args.animate and args.log is None and not args.simulate:
            raise _UsageError("--animate needs --log FILE or --simulate")
        if not (0.0 < args.fps <= 1000.0):
            raise _UsageError(f"--fps {args.fps}: allowed above 0 to 1000")
    except _UsageError as e:
        print(f"ezr.figures: {e}", file=sys.stderr)
        return 2
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("ezr.figures needs matplotlib: pip install '.[plot]'", file=sys.stderr)
        return 2
    body = ezr.RigidBody(60.0, DEFAULT_INERTIA)
    files = jump_figures(body, args.outdir, plt) + run_figures(body, args.outdir, plt)
    log = args.log
    if args.simulate:
        log = args.outdir / "sim_jump.mcap"
        ezr.simulate("jump", log=str(log))
    if log is not None:
        try:
            files += sim_figures(log, args.outdir, plt)
            if args.animate:
                files += animate(log, args.outdir, plt, fps=args.fps)
        except ImportError:
            print("sim figures need the mcap package: pip install '.[logs]'", file=sys.stderr)
            return 2
        except LogError as e:
            print(f"ezr.figures: {e}", file=sys.stderr)
            return 2
    for f in files:
        print(f)
    return 0



class LogError(ValueError):
    """A log that the simulation figures cannot use (the message names the file)."""


def read_log(path: pathlib.Path) -> dict[str, dict[str, np.ndarray]]:
    """Read an EZR MCAP log (``ezr-sim --out``, ``ezr.simulate(log=...)`` or
    ``ezr-rt loop --log``) into arrays per topic (needs ``pip install mcap``)."""
    import json

    from mcap.reader import make_reader

    cols: dict[str, dict[str, list]] = {}
    summary: dict[str, dict] = {}
    with open(path, "rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages():
            if channel.topic.startswith(("/tf", "/scene/")):
                continue  # the 3-D channels: see read_frames
            msg = json.loads(message.data)
            if channel.topic == "/ezr/metrics":
                # One message after the last tick: the run's metrics, kept as they are.
                summary[channel.topic] = msg
                continue
            topic = cols.setdefault(channel.topic, {})
            for k, v in msg.items():
                topic.setdefault(k, []).append(v)
    out: dict[str, dict[str, np.ndarray]] = dict(summary)
    for topic, c in cols.items():
        out[topic] = {}
        for k, v in c.items():
            if k in ("zmp", "foot_zmp", "zmp_ref", "zmp_cmd", "stance_sole", "names"):
                out[topic][k] = v  # may contain None or strings
                continue
            try:
                out[topic][k] = np.asarray(v, dtype=float)
            except (TypeError, ValueError):
                # Ragged (a loop log's joint arrays are empty before its first frame).
                out[topic][k] = v
    return out


def zmp_per_foot(d: dict) -> dict[int, dict[str, np.ndarray]]:
    """The ZMP of each stance foot from a simulation log read by :func:`read_log`, as the
    paper's Fig. 7 shows it: for foot 0 (left) and 1 (right), over the ticks it is the
    planned stance foot with a measured ZMP, ``t`` (s), ``measured`` (N×2, m: the measured
    ZMP relative to the real sole centre) and ``planned`` (N×2, m: the planned ZMP, before
    feedback, relative to the planned foothold), world axes."""
    plan, meas = d["/ezr/rt/plan"], d["/ezr/truth"]
    out = {}
    for foot in (0, 1):
        rows = [i for i, (f, z, zr) in enumerate(zip(plan["support_foot"], meas["zmp"], plan["zmp_ref"]))
                if int(f) == foot and z is not None and zr is not None]
        t = np.asarray([plan["t"][i] for i in rows], dtype=float)
        m = np.asarray([np.subtract(meas["zmp"][i], meas["soles"][i][foot][:2]) for i in rows], dtype=float)
        r = np.asarray([np.subtract(plan["zmp_ref"][i], plan["stance_sole"][i][:2]) for i in rows], dtype=float)
        out[foot] = {"t": t, "measured": m.reshape(-1, 2), "planned": r.reshape(-1, 2)}
    return out


def sim_figures(log: pathlib.Path, out: pathlib.Path, plt, sole=None) -> list[pathlib.Path]:
    """Figures from a simulation log: GRF (Fig. 5a/8a), torso roll and pitch (Fig. 5b), CoM
    reference against measured (Fig. 6), measured ZMP with the stance sole (Fig. 7/9)."""
    d = read_log(log)
    problem = _topics_problem(set(d))
    if problem:
        raise LogError(f"{log}: {problem}")
    plan, meas = d["/ezr/rt/plan"], d["/ezr/truth"]
    plan = {**plan, "com": plan["com_ref"], "zmp": plan["zmp_ref"], "grf_z": plan["grf_ref"]}
    t = plan["t"]
    # PlanTelemetry.phase: 0 none, 1 support, 2 flight.
    phase = (np.asarray(plan["phase"]) == 2).astype(int)
    files = []
    fig, (a, b) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    _shade_flights(a, t, phase)
    a.plot(t, meas["grf_z"][:, 1], color="tab:red", label="right foot, measured")
    a.plot(t, meas["grf_z"][:, 0], color="tab:green", label="left foot, measured")
    a.plot(t, plan["grf_z"], color="k", ls=":", lw=1, label="planned m(z̈+g)")
    a.set_ylabel("vertical GRF [N]")
    a.legend(loc="upper right", fontsize=8)
    a.set_title(f"Simulation: ground reaction force ({log.name}, planned flights shaded)")
    _shade_flights(b, t, phase)
    b.plot(t, np.degrees(meas["base_rpy"][:, 0]), label="roll")
    b.plot(t, np.degrees(meas["base_rpy"][:, 1]), label="pitch")
    b.set_ylabel("torso angle [deg]")
    b.set_xlabel("time [s]")
    b.legend(loc="upper right", fontsize=8)
    for ax in (a, b):
        ax.grid(alpha=0.3)
    files.append(_save(fig, out / "sim_grf_torso.png", plt))

    fig, axes = plt.subplots(3, 1, figsize=(7, 7.5), sharex=True)
    for k, (ax, name) in enumerate(zip(axes, "xyz")):
        _shade_flights(ax, t, phase)
        ax.plot(t, plan["com"][:, k], color="k", ls=":", label="reference")
        ax.plot(t, meas["com"][:, k], color="tab:blue", label="measured")
        ax.set_ylabel(f"CoM {name} [m]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[0].set_title("Simulation: CoM reference and measured")
    axes[2].set_xlabel("time [s]")
    files.append(_save(fig, out / "sim_com.png", plt))

    x0, x1, y0, y1 = sole or ezr.default_sole()
    zm = np.array([z if z is not None else [np.nan, np.nan] for z in meas["zmp"]], dtype=float)
    zr = np.array([z if z is not None else [np.nan, np.nan] for z in plan["zmp"]], dtype=float)
    fig, axes = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for k, (ax, lo, hi, name) in enumerate([(axes[0], x0, x1, "x"), (axes[1], y0, y1, "y")]):
        _shade_flights(ax, t, phase)
        centre = np.nanmean(zr[:, k])
        ax.plot(t, zm[:, k], color="tab:red", lw=0.8, label="measured")
        ax.plot(t, zr[:, k], color="tab:green", ls=":", label="reference")
        ax.axhline(centre + lo, color="k", ls=":", lw=1, label="stance sole")
        ax.axhline(centre + hi, color="k", ls=":", lw=1)
        ax.set_ylabel(f"ZMP {name}, world [m]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[0].set_title("Simulation: ZMP and the support polygon")
    axes[1].set_xlabel("time [s]")
    files.append(_save(fig, out / "sim_zmp.png", plt))

    # Fig. 7: per stance foot, measured ZMP on its real sole against the plan's.
    feet = zmp_per_foot(d)
    stance = [(f, n) for f, n in [(1, "right"), (0, "left")] if len(feet[f]["t"])] or [(1, "right")]
    fig, axes = plt.subplots(2, len(stance), figsize=(5 * len(stance) + 1, 6), sharex=True, squeeze=False)
    for col, (foot, name) in enumerate(stance):
        f = feet[foot]
        for row, (lo, hi, axis) in enumerate([(x0, x1, "x"), (y0, y1, "y")]):
            ax = axes[row][col]
            _shade_flights(ax, t, phase)
            ax.plot(f["t"], f["measured"][:, row], ".", ms=1.5, color="tab:red", label="measured, on the real sole")
            ax.plot(f["t"], f["planned"][:, row], ".", ms=1.5, color="tab:green", label="planned, on the foothold")
            ax.axhline(lo, color="k", ls=":", lw=1, label="sole edges")
            ax.axhline(hi, color="k", ls=":", lw=1)
            ax.set_ylabel(f"ZMP {axis} in the sole [m]")
            ax.grid(alpha=0.3)
        axes[0][col].set_title(f"{name} foot ({len(f['t'])} stance ticks)")
        axes[1][col].set_xlabel("time [s]")
    axes[0][0].legend(loc="upper right", fontsize=7)
    fig.suptitle("Simulation: ZMP per stance foot, measured against planned (cf. the paper's Fig. 7)")
    files.append(_save(fig, out / "sim_zmp_feet.png", plt))
    return files


def read_frames(path: pathlib.Path, fps: float) -> list[dict]:
    """The robot's posture at ``fps`` frames per second from a log's 3-D channels
    (``/tf``, ``/tf/plan``) with the plan's and the measurement's CoM and ZMP: one dict per
    frame with ``t`` (s, log time from the first message), ``links`` and ``plan_links``
    (name -> world position, m), ``edges`` (parent, child) names, ``phase`` (0 none, 1
    support, 2 flight), ``com_ref``, ``com``, ``zmp_ref``, ``zmp`` (m, or None)."""
    import json

    from mcap.reader import make_reader

    step = int(round(1e9 / fps))
    frames: list[dict] = []
    latest: dict[str, dict] = {}
    t0 = None
    next_t = None

    def world(tf):
        parent = {t["child_frame_id"]: t for t in tf["transforms"]}
        cache: dict[str, np.ndarray] = {"world": np.eye(4)}

        def pose(frame):
            if frame in cache:
                return cache[frame]
            t = parent[frame]
            q, p = t["rotation"], t["translation"]
            x, y, z, w = q["x"], q["y"], q["z"], q["w"]
            m = np.eye(4)
            m[:3, :3] = [
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
            ]
            m[:3, 3] = [p["x"], p["y"], p["z"]]
            cache[frame] = pose(t["parent_frame_id"]) @ m
            return cache[frame]

        edges = [(t["parent_frame_id"], t["child_frame_id"]) for t in tf["transforms"]]
        return {f: pose(f)[:3, 3] for f in parent}, edges

    def emit(stamp):
        tf, plan = latest.get("/tf"), latest.get("/tf/plan")
        if tf is None or plan is None or not any(t["parent_frame_id"] == "world" for t in tf["transforms"]):
            return
        links, edges = world(tf)
        plan_links, _ = world(plan)
        p = latest.get("/ezr/rt/plan", {})
        tr = latest.get("/ezr/truth", {})
        zr = None
        if p.get("zmp_ref") is not None and p.get("stance_sole") is not None:
            zr = [p["stance_sole"][0] + p["zmp_ref"][0], p["stance_sole"][1] + p["zmp_ref"][1]]
        frames.append({
            "t": (stamp - t0) * 1e-9, "links": links, "plan_links": plan_links,
            "edges": [e for e in edges if e[0] != "world"], "phase": p.get("phase", 0),
            "com_ref": p.get("com_ref"), "com": tr.get("com"), "zmp_ref": zr, "zmp": tr.get("zmp"),
        })

    with open(path, "rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages(
            topics=["/tf", "/tf/plan", "/ezr/rt/plan", "/ezr/truth"], log_time_order=True
        ):
            if t0 is None:
                t0 = message.log_time
                next_t = t0
            # A frame per period, from the newest message of each topic before it.
            while message.log_time > next_t and channel.topic == "/tf":
                emit(next_t)
                next_t += step
            latest[channel.topic] = json.loads(message.data)
    if t0 is not None and next_t is not None and not frames:
        emit(next_t)
    if not frames:
        raise LogError(f"--log {path}: no /tf transforms rooted at world (a log written before EZR logged 3-D channels?)")
    return frames


def animate(log: pathlib.Path, out: pathlib.Path, plt, fps: float = 25.0) -> list[pathlib.Path]:
    """``animation.gif``: the robot of log ``log`` in side (x-z) and front (y-z) views,
    stick figures of the measured (dark) and planned (green) postures, with the planned
    (green) and measured (red) CoM and ZMP; and ``animation_frame.png``, the frame in the
    middle of the first flight (or the middle frame)."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    frames = read_frames(log, fps)
    allp = np.array([p for f in frames for p in f["links"].values()])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.15
    fig, axes = plt.subplots(1, 2, figsize=(8, 4.5))
    views = [(0, "x (m), side view"), (1, "y (m), front view")]

    def draw(k):
        f = frames[k]
        for ax, (h, label) in zip(axes, views):
            ax.clear()
            ax.set_xlim(lo[h] - pad, hi[h] + pad)
            ax.set_ylim(-0.05, hi[2] + pad)
            ax.set_aspect("equal")
            ax.set_xlabel(label)
            ax.set_ylabel("z (m)")
            ax.axhline(0.0, color="0.5", lw=1)
            for links, c, lw in [(f["plan_links"], "tab:green", 1.0), (f["links"], "0.15", 2.5)]:
                prefix = "plan/" if links is f["plan_links"] else ""
                for a, b in f["edges"]:
                    pa, pb = links.get(prefix + a), links.get(prefix + b)
                    if pa is not None and pb is not None:
                        ax.plot([pa[h], pb[h]], [pa[2], pb[2]], color=c, lw=lw)
            # Measured filled, planned hollow on top (they often coincide).
            for key, c, fill in [("com", "tab:red", "tab:red"), ("com_ref", "tab:green", "none")]:
                if f[key] is not None:
                    ax.plot(f[key][h], f[key][2], "o", color=c, mfc=fill, ms=8, mew=2)
            for key, c, fill in [("zmp", "tab:red", "tab:red"), ("zmp_ref", "tab:green", "none")]:
                if f[key] is not None:
                    ax.plot(f[key][h], 0.0, "^", color=c, mfc=fill, ms=9, mew=2)
        phase = {1: "support", 2: "flight"}.get(f["phase"], "")
        fig.suptitle(f"t = {f['t']:.2f} s  {phase}  (green: planned, red/dark: measured)")
        return []

    anim = FuncAnimation(fig, draw, frames=len(frames), blit=False)
    gif = out / "animation.gif"
    anim.save(gif, writer=PillowWriter(fps=fps))
    flights = [k for k, f in enumerate(frames) if f["phase"] == 2]
    if flights:
        first = [k for k in flights if k - flights[0] == flights.index(k)]
        k = first[len(first) // 2]
    else:
        k = len(frames) // 2
    draw(k)
    png = out / "animation_frame.png"
    fig.savefig(png, dpi=100)
    plt.close(fig)
    return [gif, png]


if __name__ == "__main__":
    sys.exit(main())
