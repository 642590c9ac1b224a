"""codesign.lqr against python-control's control.lqr: same order, conventions and numbers."""

import numpy as np
import pytest

import codesign

control = pytest.importorskip("control")

PAPER_A = [
    [0.0, 1.0, 0.0, 0.0],
    [0.0, -0.1739, 2.1326, -0.2899],
    [0.0, 0.0, 0.0, 1.0],
    [0.0, -0.3106, 21.3261, -0.5176],
]
PAPER_B = [[0.0], [0.5797], [0.0], [1.0352]]


def random_system(rng, n, m):
    a = rng.normal(size=(n, n))
    b = rng.normal(size=(n, m))
    c = rng.normal(size=(max(1, n // 2), n))
    q = c.T @ c + 1e-3 * np.eye(n)  # semidefinite-ish, detectable
    g = rng.normal(size=(m, m))
    r = g @ g.T + 0.5 * np.eye(m)
    return a, b, q, r


def systems():
    yield "double integrator", [[0, 1], [0, 0]], [[0], [1]], np.eye(2), [[1]]
    yield "paper cart-pole", PAPER_A, PAPER_B, np.eye(4), [[0.1]]
    yield "paper cart-pole R=1", PAPER_A, PAPER_B, np.diag([1, 2, 3, 4]), [[1.0]]
    yield "stable, heavy R", [[-1, 2], [0, -3]], [[0], [1]], np.eye(2), [[100.0]]
    rng = np.random.default_rng(15)
    for n, m in [(3, 1), (4, 2), (6, 2), (8, 3), (12, 4)]:
        yield f"random {n}x{m}", *random_system(rng, n, m)


def rel(x, y):
    return np.max(np.abs(np.asarray(x) - y)) / max(np.max(np.abs(y)), 1e-300)


@pytest.mark.parametrize("name,a,b,q,r", list(systems()), ids=lambda v: v if isinstance(v, str) else "")
def test_lqr_matches_python_control(name, a, b, q, r):
    k, x, e = codesign.lqr(a, b, q, r)
    kc, sc, ec = control.lqr(np.array(a, float), np.array(b, float), q, np.array(r, float))
    assert k.shape == np.shape(kc) and x.shape == np.shape(sc) and e.shape == np.shape(ec)
    assert e.dtype == np.complex128
    assert rel(k, kc) < 1e-6, name
    assert rel(x, sc) < 1e-6, name
    key = lambda z: (round(z.real, 6), round(z.imag, 6))  # noqa: E731
    np.testing.assert_allclose(
        sorted(e, key=key), sorted(ec, key=key), rtol=1e-6, atol=1e-9 * np.max(np.abs(ec))
    )
    # codesign's E is sorted by real, then imaginary part; python-control's is in LAPACK order.
    assert list(e) == sorted(e, key=lambda z: (z.real, z.imag))


def test_the_paper_gain():
    k, _, _ = codesign.lqr(PAPER_A, PAPER_B, np.eye(4), 0.1)  # a scalar R
    np.testing.assert_allclose(k, [[-3.16228, -6.59902, 66.48990, 14.80103]], atol=1e-5)


def test_a_state_space_system_and_a_1d_b():
    sys = control.ss(PAPER_A, PAPER_B, np.eye(4), np.zeros((4, 1)))
    k1, x1, e1 = codesign.lqr(sys, np.eye(4), [[0.1]])
    k2, x2, e2 = codesign.lqr(PAPER_A, np.ravel(PAPER_B), np.eye(4), 0.1)
    np.testing.assert_array_equal(k1, k2)
    np.testing.assert_array_equal(x1, x2)
    np.testing.assert_array_equal(e1, e2)


def test_bad_inputs():
    with pytest.raises(codesign.DataError, match="NaN or infinite"):
        codesign.lqr([[0, 1], [0, np.nan]], [[0], [1]], np.eye(2), 1)
    with pytest.raises(ValueError, match="not stabilisable"):
        codesign.lqr([[1, 0], [0, 1]], [[1], [0]], np.eye(2), 1)
    with pytest.raises(ValueError, match="dimension mismatch"):
        codesign.lqr(np.eye(3), [[0], [1]], np.eye(2), 1)
    with pytest.raises(ValueError, match="R is not positive definite"):
        codesign.lqr([[0, 1], [0, 0]], [[0], [1]], np.eye(2), -1)
    with pytest.raises(TypeError, match="R is missing"):
        codesign.lqr(np.eye(2), [[0], [1]], np.eye(2))
