"""Problems and libraries: ProblemError with the CLI's message, check, components, version."""

import re

import pytest

import codesign
from conftest import ROOT

try:
    import tomllib
except ImportError:  # Python < 3.11
    tomllib = None

BAD = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "tests/fixtures/bad").glob("*.toml"))
assert BAD, "no bad problem fixtures found"


def test_version_is_cargos(cli):
    assert isinstance(codesign.__version__, str)
    assert cli("--version").stdout.split() == ["codesign", codesign.__version__]


def test_errors_are_value_errors():
    assert issubclass(codesign.ProblemError, ValueError)
    assert issubclass(codesign.DataError, ValueError)
    assert codesign.ProblemError.__module__ == "codesign"


def test_a_missing_problem_is_a_problem_error(tmp_path):
    missing = tmp_path / "nope.toml"
    for f in (codesign.run, codesign.check):
        with pytest.raises(codesign.ProblemError, match=re.escape(str(missing)) + ": cannot read"):
            f(missing)


@pytest.mark.parametrize("path", BAD)
def test_a_malformed_problem_has_the_cli_message(path, cli):
    want = cli("check", path, check=False)
    assert want.returncode == 2
    with pytest.raises(codesign.ProblemError) as e:
        codesign.check(path)
    assert "error: " + str(e.value) == want.stderr.strip()
    with pytest.raises(codesign.ProblemError):
        codesign.run(path)


def test_the_error_names_file_line_and_key():
    with pytest.raises(codesign.ProblemError) as e:
        codesign.run("tests/fixtures/bad/unknown_key.toml")
    err = e.value
    assert (err.file, err.line, err.column, err.key) == (
        "tests/fixtures/bad/unknown_key.toml", 9, 1, "controller.gain_scale"
    )
    assert err.message.startswith("unknown field `gain_scale`")
    assert str(err).startswith("tests/fixtures/bad/unknown_key.toml:9:1: controller.gain_scale: ")


@pytest.mark.skipif(tomllib is None, reason="tomllib needs Python 3.11")
def test_a_malformed_dict_problem_names_the_key(root):
    with open(root / "problems/paper-simulation.toml", "rb") as f:
        spec = tomllib.load(f)
    spec["controller"]["gain_scale"] = 2.0
    with pytest.raises(codesign.ProblemError) as e:
        codesign.run(spec)
    assert e.value.key == "controller.gain_scale" and e.value.line is None
    assert str(e.value).startswith("<dict>: controller.gain_scale: unknown field")
    spec["controller"].pop("gain_scale")
    spec["plant"]["a"][1][1] = None
    with pytest.raises(codesign.ProblemError, match=r"<dict>: plant\.a\[1\]\[1\]: None has no TOML"):
        codesign.run(spec)
    spec["plant"]["a"][1][1] = object()
    with pytest.raises(codesign.ProblemError, match=r"plant\.a\[1\]\[1\]: a object has no TOML"):
        codesign.check(spec)


def test_a_problem_of_the_wrong_type():
    with pytest.raises(TypeError, match="expected a path"):
        codesign.run(42)


@pytest.mark.skipif(tomllib is None, reason="tomllib needs Python 3.11")
def test_numpy_arrays_in_a_dict_problem(root):
    import numpy as np

    with open(root / "problems/paper-simulation.toml", "rb") as f:
        spec = tomllib.load(f)
    spec["plant"]["a"] = np.array(spec["plant"]["a"])
    spec["controller"]["q"] = np.ones(4)
    assert codesign.check(spec)["states"] == 4


def test_check_reports_what_the_cli_prints(cli):
    path = "problems/paper-scenario1.toml"
    s = codesign.check(path)
    line = (
        f"{path}: ok ({s['plant']} plant, {s['states']} states, {s['dofs']} DoFs; "
        f"{s['controller']} controller; {s['disturbances']} disturbances, {s['trials']} trials; "
        f"{s['studies']} studies)"
    )
    assert cli("check", path).stdout.strip() == line
    assert s["name"] == "paper-scenario1"


def test_components_equal_the_cli_json(cli_json):
    assert codesign.components() == cli_json("components")
    got = codesign.components("spiral", angular=True)
    assert got == cli_json("components", "--class", "spiral", "--angular")
    assert got["suggestions"][0]["component"] == "torsional_spring"
    lib = "tests/fixtures/components_extension.toml"
    assert codesign.components(library=lib) == cli_json("components", "--library", lib)


def test_bad_component_requests(cli):
    with pytest.raises(ValueError, match='cls: unknown class "center": expected one of'):
        codesign.components("center")
    bad = "tests/fixtures/components_malformed.toml"
    with pytest.raises(codesign.ProblemError) as e:
        codesign.components(library=bad)
    assert "error: " + str(e.value) == cli("components", "--library", bad, check=False).stderr.strip()


def test_help_is_useful():
    for f in (codesign.run, codesign.fit, codesign.lqr, codesign.components, codesign.check):
        assert len(f.__doc__) > 200, f.__name__
    assert "GIL" in codesign.run.__doc__ and "Ctrl-C" in codesign.run.__doc__
    assert "from_peak_velocity" in codesign.fit.__doc__
    assert "control.lqr" in codesign.lqr.__doc__


def test_no_panic_crosses_into_python():
    # Every entry point runs inside one guard; a panic there is a RuntimeError (pyo3's own
    # PanicException would be a BaseException that `except Exception` does not catch).
    with pytest.raises(RuntimeError, match="codesign internal error: boom"):
        codesign._codesign._panic_for_tests("boom")
    # The extreme inputs most likely to reach an unguarded index are clean errors.
    import numpy as np

    for n in (0, 1, 2):
        t = np.arange(n, dtype=float)
        with pytest.raises(codesign.DataError):
            codesign.fit(t, t)
    with pytest.raises(ValueError):
        codesign.lqr(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((0, 0)), 1)


@pytest.mark.skipif(tomllib is None, reason="tomllib needs Python 3.11")
def test_relative_paths_in_a_dict_resolve_against_the_current_directory(root, monkeypatch):
    with open(root / "problems/user-laws-cart-pole.toml", "rb") as f:
        spec = tomllib.load(f)
    assert spec["components"] == "libraries/pivot-laws.toml"
    with pytest.raises(codesign.ProblemError, match="libraries/pivot-laws.toml"):
        codesign.check(spec)  # from the repository root there is no libraries/ folder
    monkeypatch.chdir(root / "problems")
    assert codesign.check(spec) == codesign.check("user-laws-cart-pole.toml")


@pytest.mark.parametrize(
    "problem", ["problems/paper-simulation.toml", "problems/double-pendulum-acrobot.toml"]
)
def test_linearise_equals_the_cli(problem, cli):
    import json

    import numpy as np

    want = json.loads(cli("linearise", problem, "--json").stdout)
    got = codesign.linearise(ROOT / problem)
    assert got["states"] == want["states"] and got["inputs"] == want["inputs"]
    for key in ("a", "b", "u0", "operating_point"):
        assert isinstance(got[key], np.ndarray)
        np.testing.assert_array_equal(got[key], np.asarray(want[key], dtype=float))
