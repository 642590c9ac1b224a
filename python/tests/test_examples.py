"""The example scripts run (and keep running) against the installed package."""

import runpy
import sys

import pytest


def test_quickstart(tmp_path, monkeypatch, capsys, root):
    pytest.importorskip("matplotlib")
    monkeypatch.setattr(sys, "argv", ["quickstart.py", str(tmp_path)])
    runpy.run_path(str(root / "examples" / "quickstart.py"), run_name="__main__")
    out = capsys.readouterr().out
    assert "recording: spiral" in out and "optimum k = " in out
    assert (tmp_path / "portrait.png").is_file()
