"""DataFrames (pandas) and portrait plots (matplotlib), where those are installed."""

import numpy as np
import pytest

import codesign

FREE = "tests/fixtures/fit_free_swing_01.csv"


def swing_fit():
    d = np.genfromtxt(FREE, delimiter=",", names=True)
    return codesign.fit(d["t"], d["angle_deg"], q_name="angle_deg", from_peak_velocity=True)


def test_run_frames_are_the_report_tables(tmp_path):
    pd = pytest.importorskip("pandas")
    r = codesign.run("problems/paper-scenario2.toml", out=tmp_path)
    frames = codesign.to_frames(r)
    assert set(frames) == {"sweep", "trials"}
    sweep, trials = frames["sweep"], frames["trials"]
    pd.testing.assert_frame_equal(sweep, pd.read_csv(tmp_path / "sweep.csv"))
    study = r["studies"][0]
    per_row = [len(row["per_disturbance"]) or 1 for row in study["sweep"]]
    assert len(sweep) == sum(per_row)
    assert list(sweep["value"].unique()) == [row["value"] for row in study["sweep"]]
    # 20 trials per disturbance at the baseline and at every sweep value.
    n_dist = len(study["sweep"][0]["per_disturbance"])
    assert (trials["point"] == "baseline").sum() == 20 * n_dist
    assert (trials["point"] == "sweep").sum() == 20 * n_dist * len(study["sweep"])
    assert r.to_frames().keys() == frames.keys()


def test_fit_frames():
    pytest.importorskip("pandas")
    r = swing_fit()
    f = codesign.to_frames(r)
    fits = f["fits"].set_index("family")
    assert fits.loc[r["best"], "best"] and fits["best"].sum() == 1
    assert fits.loc["spiral", "C"] == r["costs"]["spiral"]
    assert fits.loc["spiral", "w"] == r["params"]["spiral"]["w"]
    p = f["portrait"]
    assert len(p) == len(r.t) and p["in_window"].sum() == r["window"]["samples"]


def test_to_frames_refuses_other_things():
    pytest.importorskip("pandas")
    with pytest.raises(TypeError, match="expected a result of codesign.run or codesign.fit"):
        codesign.to_frames({"problem": "x"})


def test_plot_portrait(tmp_path):
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    r = swing_fit()
    ax = codesign.plot_portrait(r, whole_record=True)
    labels = [line.get_label() for line in ax.get_lines()]
    assert labels[:2] == ["record", "data (fit window)"]
    assert len(labels) == 2 + len(r.templates)
    assert any(lab.startswith(r["best"]) and lab.endswith("decided") for lab in labels)
    ax.figure.savefig(tmp_path / "portrait.png")
    assert (tmp_path / "portrait.png").stat().st_size > 10_000
    ax = codesign.plot_portrait(r, families=["spiral", "centre"])
    assert len(ax.get_lines()) == 3
    with pytest.raises(ValueError, match="no fitted template 'spirals'"):
        codesign.plot_portrait(r, families=["spirals"])
