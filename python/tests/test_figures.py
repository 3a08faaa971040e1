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
