import subprocess
import sys

import pytest

pytest.importorskip("matplotlib")


def test_figures_command_writes_pngs(tmp_path):
    out = subprocess.run([sys.executable, "-m", "ezr.figures", str(tmp_path / "figs")],
                         capture_output=True, text=True, check=True)
    names = ["jump_grf_com_z.png", "jump_zmp.png", "run_com.png", "run_zmp.png", "run_grf.png"]
    for n in names:
        p = tmp_path / "figs" / n
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", n
        assert p.stat().st_size > 20_000, n  # a real plot, not an empty canvas
        assert str(p) in out.stdout


def _figures(*args):
    return subprocess.run([sys.executable, "-m", "ezr.figures", *map(str, args)],
                          capture_output=True, text=True, timeout=120)


def _assert_one_line_error(p, path, why):
    assert p.returncode == 2, (p.returncode, p.stderr)
    assert "Traceback" not in p.stderr, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    assert str(path) in lines[0] and why in lines[0], lines[0]
    assert p.stdout == "", p.stdout  # refused before any figure was made


def test_figures_refuses_a_missing_log(tmp_path):
    log = tmp_path / "no_such.mcap"
    _assert_one_line_error(_figures(tmp_path / "figs", "--log", log), log, "no such file")


def test_figures_refuses_a_log_that_is_not_mcap(tmp_path):
    log = tmp_path / "notes.mcap"
    log.write_text("not an MCAP file\n")
    _assert_one_line_error(_figures(tmp_path / "figs", "--log", log), log, "not an MCAP file")


def test_figures_refuses_a_truncated_mcap_log(tmp_path):
    pytest.importorskip("mcap")
    log = tmp_path / "cut.mcap"
    log.write_bytes(b"\x89MCAP0\r\n\x01\x02")
    _assert_one_line_error(_figures(tmp_path / "figs", "--log", log), log, "not a readable MCAP")


def test_figures_refuses_an_outdir_that_is_a_file(tmp_path):
    out = tmp_path / "figs"
    out.write_text("a file\n")
    _assert_one_line_error(_figures(out), out, "not a directory")
    inner = out / "sub"  # under a file: cannot be created
    _assert_one_line_error(_figures(inner), inner, "cannot create")


def test_animation_of_a_log_has_a_frame_per_period_and_moves(tmp_path):
    """--animate: a GIF with one frame per 1/fps of the log's /tf, side and front views;
    its frames change as the robot jumps."""
    pytest.importorskip("mcap")
    PIL = pytest.importorskip("PIL.Image")
    import json
    import math

    import numpy as np
    from mcap.reader import make_reader

    import ezr

    log = tmp_path / "hop.mcap"
    ezr.simulate("hop", log=str(log))
    with open(log, "rb") as f:
        stamps = [m.log_time for _, _, m in make_reader(f).iter_messages(topics=["/tf"])]
    fps = 20
    p = _figures(tmp_path / "figs", "--log", log, "--animate", "--fps", fps)
    assert p.returncode == 0, p.stderr
    gif = tmp_path / "figs" / "animation.gif"
    assert str(gif) in p.stdout
    im = PIL.open(gif)
    want = math.ceil((stamps[-1] - stamps[0]) / (1e9 / fps))
    assert im.n_frames == want, (im.n_frames, want)
    frames = []
    for k in [0, want // 4, want // 2]:
        im.seek(k)
        frames.append(np.asarray(im.convert("L"), dtype=float))
    assert np.abs(frames[0] - frames[1]).mean() > 0.5
    assert np.abs(frames[1] - frames[2]).mean() > 0.5
    png = tmp_path / "figs" / "animation_frame.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_animate_without_a_log_is_refused(tmp_path):
    p = _figures(tmp_path / "figs", "--animate")
    assert p.returncode == 2 and "--animate needs" in p.stderr, p.stderr
