"""codesign.fit: equal to `codesign fit --json` on the same data; DataError for bad arrays."""

import numpy as np
import pytest

import codesign

FIX = "tests/fixtures/"


def load(name):
    return np.genfromtxt(FIX + name, delimiter=",", names=True)


def same_as_cli(got, want):
    """Equal documents, but for where the data came from (a file vs arrays)."""
    gi, wi = dict(got["input"]), dict(want["input"])
    assert (gi.pop("file"), gi.pop("format"), gi.pop("notes")) == ("<arrays>", "arrays", [])
    for k in ("file", "format", "notes"):
        wi.pop(k)
    assert gi == wi
    assert {k: v for k, v in got.items() if k != "input"} == {
        k: v for k, v in want.items() if k != "input"
    }


def test_a_recording_fits_as_the_cli_fits_its_file(cli_json):
    d = load("fit_free_swing_01.csv")
    got = codesign.fit(d["t"], d["angle_deg"], q_name="angle_deg")
    want = cli_json("fit", FIX + "fit_free_swing_01.csv", "--q", "angle_deg")
    same_as_cli(got, want)
    assert got["best"] in got["costs"]
    assert got["input"]["preparation"]["degrees"] == "name 'angle_deg'"
    assert got["input"]["qdot"]["source"] == "savitzky_golay"


def test_options_are_the_cli_flags(cli_json):
    d = load("fit_free_swing_01.csv")
    got = codesign.fit(
        list(d["t"]),  # sequences work too
        d["angle_deg"],
        q_name="angle_deg",
        from_peak_velocity=True,
        rule="argmin",
        window_to=3.0,
        equilibrium="auto",
        sg_half_width=8,
    )
    want = cli_json(
        "fit", FIX + "fit_free_swing_01.csv", "--q", "angle_deg", "--from-peak-velocity",
        "--rule", "argmin", "--to", "3", "--equilibrium", "auto", "--sg-half-width", "8",
    )
    same_as_cli(got, want)
    assert got["rule"] == "argmin" and got["window"]["start_index"] > 0


def test_degrees_flag_and_window_from(cli_json):
    d = load("fit_free_swing_01.csv")
    got = codesign.fit(d["t"], d["angle_deg"], degrees=True, window_from=0.5, normalise=True)
    want = cli_json(
        "fit", FIX + "fit_free_swing_01.csv", "--q", "angle_deg", "--degrees", "--from", "0.5",
        "--normalise",
    )
    # The names differ (q vs angle_deg); everything fitted is equal.
    assert got["input"]["q"] == "q" and want["input"]["q"] == "angle_deg"
    assert {k: v for k, v in got.items() if k != "input"} == {
        k: v for k, v in want.items() if k != "input"
    }


def test_a_measured_velocity_and_named_columns(cli_json):
    d = load("fit_saddle.csv")
    got = codesign.fit(
        d["time"], d["theta"], d["theta_dot"],
        time_name="time", q_name="theta", qdot_name="theta_dot",
    )
    want = cli_json(
        "fit", FIX + "fit_saddle.csv", "--time", "time", "--q", "theta", "--qdot", "theta_dot"
    )
    same_as_cli(got, want)
    assert got["best"] == "saddle"
    assert got["input"]["qdot"] == {"source": "column", "column": "theta_dot"}


def test_uneven_sampling(cli_json):
    d = load("fit_spiral_uneven.csv")
    got = codesign.fit(d["t"], d["q"], d["qdot"], unstable=True)
    same_as_cli(got, cli_json("fit", FIX + "fit_spiral_uneven.csv", "--unstable"))


def test_the_result_carries_the_series_and_templates():
    d = load("fit_free_swing_01.csv")
    r = codesign.fit(d["t"], d["angle_deg"], degrees=True)
    assert r.t.shape == r.q.shape == r.qdot.shape == (len(d["t"]),)
    np.testing.assert_allclose(r.q, np.radians(d["angle_deg"]), rtol=1e-12)
    assert set(r.templates) == set(r["costs"])
    qh, qdh = r.templates[r["best"]]
    assert qh.shape == qdh.shape == r.q[r.window].shape


def test_templates_follow_the_data_from_the_window_start():
    t = np.linspace(0.0, 6.0, 1501)
    q = np.exp(-0.3 * t) * np.sin(4.0 * t)
    qd = np.exp(-0.3 * t) * (4.0 * np.cos(4.0 * t) - 0.3 * np.sin(4.0 * t))
    r = codesign.fit(t, q, qd, window_from=1.0)
    assert r["best"] == "spiral" and r.window.start > 0
    qh, qdh = r.templates["spiral"]
    np.testing.assert_allclose(qh, q[r.window], atol=1e-6)
    np.testing.assert_allclose(qdh, qd[r.window], atol=1e-6)


def swing(n=200):
    t = np.linspace(0.0, 4.0, n)
    return t, np.exp(-0.5 * t) * np.cos(5 * t)


def test_nan_is_a_data_error():
    t, q = swing()
    q[17] = np.nan
    with pytest.raises(codesign.DataError, match=r"q\[17\] is NaN"):
        codesign.fit(t, q)
    qd = np.zeros_like(t)
    qd[3] = np.inf
    with pytest.raises(codesign.DataError, match=r"qdot\[3\] is inf"):
        codesign.fit(t, swing()[1], qd)


def test_lengths_that_differ_are_a_data_error():
    t, q = swing()
    with pytest.raises(codesign.DataError, match=r"t and q differ in length \(200 and 199\)"):
        codesign.fit(t, q[:-1])
    with pytest.raises(codesign.DataError, match="t and qdot differ in length"):
        codesign.fit(t, q, q[:10])


def test_too_few_samples_is_the_cli_error(cli):
    d = load("fit_too_few.csv")
    with pytest.raises(codesign.DataError) as e:
        codesign.fit(d["t"], d["q"], d["qdot"])
    msg = cli("fit", FIX + "fit_too_few.csv", check=False).stderr.strip()
    assert str(e.value) == msg.replace("error: " + FIX + "fit_too_few.csv", "<arrays>")
    assert "at least 20 are needed" in str(e.value)


def test_other_bad_data():
    t, q = swing()
    with pytest.raises(codesign.DataError, match="constant in the fit window"):
        codesign.fit(t, np.full_like(t, 1.5))
    with pytest.raises(codesign.DataError, match="time must not go back"):
        codesign.fit(t[::-1], q)
    with pytest.raises(codesign.DataError, match="expected a 1-D array"):
        codesign.fit(np.c_[t, t], q)
    with pytest.raises(codesign.DataError, match="not an array of numbers"):
        codesign.fit(["a", "b"], q)
    with pytest.raises(codesign.DataError, match="window_from 9: outside column 't'"):
        codesign.fit(t, q, window_from=9.0)


def test_bad_options_are_value_errors_naming_the_keyword():
    t, q = swing()
    with pytest.raises(ValueError, match="rule: unknown rule 'best'") as e:
        codesign.fit(t, q, rule="best")
    assert not isinstance(e.value, codesign.DataError)
    with pytest.raises(ValueError, match="window_to 1 must come after window_from 2"):
        codesign.fit(t, q, window_from=2.0, window_to=1.0)
    with pytest.raises(ValueError, match="equilibrium"):
        codesign.fit(t, q, equilibrium="settled")
    with pytest.raises(ValueError, match="cannot both be set"):
        codesign.fit(t, q, degrees=True, radians=True)
    with pytest.raises(ValueError, match="cannot both be set"):
        codesign.fit(t, q, from_peak_velocity=True, window_from=1.0)
