"""Control co-design by phase portraits, from Python.

The method of "Phase portraits as a design tool for physical adaptation" (IEEE Access 7, 2019),
extended: classify one joint's phase portrait by template fits, map the class to physical
components, and tune the component's magnitude against the controller's cost. This package
calls the same Rust library as the ``codesign`` command-line tool, through the same code paths:
each function returns what the tool's ``--json`` output holds.

Functions:

- :func:`run` -- a problem file or dict through the whole method (``codesign run --json``).
- :func:`fit` -- classify a recorded series given as arrays (``codesign fit --json``).
- :func:`lqr` -- an LQR design, ``(K, X, E)`` as python-control's ``control.lqr``.
- :func:`components` -- the component library, or its ranking for a class.
- :func:`check` -- validate a problem without simulating.
- :func:`to_frames` -- pandas DataFrames of a result (needs pandas).
- :func:`plot_portrait` -- a fitted portrait with its templates (needs matplotlib:
  ``pip install codesign[plot]``).

Errors: :class:`ProblemError` (a bad problem or component library: the tool's one-line message
naming file, line and key) and :class:`DataError` (arrays that cannot be fitted), both
``ValueError`` subclasses.
"""

from __future__ import annotations

import os
import warnings
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _codesign
from ._codesign import DataError, ProblemError, __version__
from ._results import FitResult, RunResult, to_frames
from .plot import plot_portrait

__all__ = [
    "DataError",
    "FitResult",
    "ProblemError",
    "RunResult",
    "__version__",
    "check",
    "components",
    "fit",
    "linearise",
    "lqr",
    "plot_portrait",
    "run",
    "to_frames",
]

Problem = Union[str, "os.PathLike[str]", Mapping[str, Any]]
ArrayLike = Union[np.ndarray, Sequence[float]]


def run(
    problem: Problem,
    *,
    jobs: Optional[int] = None,
    out: Union[str, "os.PathLike[str]", None] = None,
) -> RunResult:
    """Run a problem through the whole method, as ``codesign run --json``.

    Args:
        problem: a path to a TOML problem file, or a dict with the file's structure (tables as
            dicts, ``[[study]]`` as a list of dicts; numpy arrays allowed). Relative paths
            inside a dict (``components = "lib.toml"``) resolve against the current directory;
            inside a file, against the file's folder.
        jobs: worker threads (a pool local to this call; default: all cores). Results do not
            depend on it.
        out: also write the report folder there (``report.md``, ``result.json``, CSV, SVG
            figures), as ``codesign run --out``.

    Returns:
        A :class:`RunResult`: a dict equal to the tool's ``--json`` document (``problem``,
        ``controller``, ``studies``, ``timing``; only ``timing`` differs between runs), with the
        report's ``sweep.csv`` and ``trials.csv`` texts for :func:`to_frames`.

    Raises:
        ProblemError: the problem is missing or invalid (the message names file, line and key;
            for a dict, the key).

    The GIL is released while the method runs. Ctrl-C (KeyboardInterrupt) returns at once and
    writes no report; the work stops after the study it is in and is discarded.
    """
    doc, sweep, trials = _codesign.run(problem, jobs=jobs, out=out)
    return RunResult(doc, sweep_csv=sweep, trials_csv=trials)


def _series(name: str, x: ArrayLike) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise DataError(f"{name}: not an array of numbers ({e})") from None
    if a.ndim != 1:
        raise DataError(f"{name}: expected a 1-D array, got shape {a.shape}")
    return a


def fit(
    t: ArrayLike,
    q: ArrayLike,
    qdot: Optional[ArrayLike] = None,
    *,
    from_peak_velocity: bool = False,
    window_from: Optional[float] = None,
    window_to: Optional[float] = None,
    rule: str = "bic",
    normalise: bool = False,
    unstable: bool = False,
    sg_half_width: Optional[int] = None,
    degrees: bool = False,
    radians: bool = False,
    unwrap: bool = False,
    equilibrium: Union[float, str, None] = None,
    time_name: str = "t",
    q_name: str = "q",
    qdot_name: str = "qdot",
    q_unit: Optional[str] = None,
) -> FitResult:
    """Classify one DoF's recorded series, as ``codesign fit --json`` on a file of these columns.

    Fits the template families of the paper's Table 1 (spiral, centre, star, improper, node,
    saddle) and decides the class, with the tool's method: with ``qdot``, eq (5) on position and
    velocity; without, the templates are fitted to the position alone and eq (5)'s C uses a
    Savitzky-Golay derivative of ``q`` (the result's ``method``, ``noise``, ``weights``,
    ``confidence`` and ``ambiguous`` say how the class was decided).

    Args:
        t, q, qdot: time (s, not going back; repeated samples are merged), position and
            optional velocity: 1-D arrays or sequences of equal length, finite.
        from_peak_velocity: fit from the sample of peak ``|qdot|`` on (the paper's rule for
            experiments); ``--from-peak-velocity``.
        window_from: fit from this many seconds after the record's start (``--from``).
        window_to: use the record up to this many seconds after its start (``--to``).
        rule: decision rule, ``"bic"`` (default), ``"aic"`` or ``"argmin"`` (the paper's plain
            argmin C).
        normalise: divide q and qdot by the peak ``|q|`` in the window before fitting.
        unstable: also fit the growing variants.
        sg_half_width: half-width in samples of the Savitzky-Golay window (default: from the
            data).
        degrees, radians: the position is (is not) in degrees; by default degrees are detected
            from ``q_name``/``q_unit`` as from a file's header (``"angle_deg"``, ``"deg"``).
        unwrap: remove wraps at +-pi (+-180 in degrees).
        equilibrium: subtract this value (in the data's unit), or ``"auto"`` (the settled tail).
        time_name, q_name, qdot_name, q_unit: the names a file's header would give; they appear
            in the result's ``input`` and messages.

    Returns:
        A :class:`FitResult`: a dict equal to the tool's document for one file (``best``,
        ``costs``, ``params``, ``eigenvalues``, ``weights``, ``window``, ``input``, ...;
        ``input.file`` is ``"<arrays>"`` and ``input.format`` ``"arrays"``), with the prepared
        series (``qdot`` measured or the derivative C used) and the fitted templates as arrays for
        :func:`plot_portrait`.

    Raises:
        DataError: NaN or infinite values, lengths that differ, time going back, too few
            samples, a constant signal, a window outside the record.
        ValueError: an invalid option (unknown rule, ``window_to <= window_from``, ...).
    """
    ts, qs = _series(time_name, t), _series(q_name, q)
    ds = None if qdot is None else _series(qdot_name, qdot)
    doc, tp, qp, dp, templates = _codesign.fit(
        ts,
        qs,
        ds,
        from_peak_velocity=from_peak_velocity,
        window_from=window_from,
        window_to=window_to,
        rule=rule,
        normalise=normalise,
        unstable=unstable,
        sg_half_width=sg_half_width,
        degrees=degrees,
        radians=radians,
        unwrap=unwrap,
        equilibrium=equilibrium,
        time_name=time_name,
        q_name=q_name,
        qdot_name=qdot_name,
        q_unit=q_unit,
    )
    return FitResult(doc, t=tp, q=qp, qdot=dp, templates=templates)


def _matrix(name: str, x: Any, column: bool = False) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name}: not a matrix of numbers ({e})") from None
    if a.ndim == 1 and column:
        a = a.reshape(-1, 1)
    a = np.atleast_2d(a)
    if a.ndim != 2:
        raise ValueError(f"{name}: expected a matrix, got shape {a.shape}")
    return a


def lqr(A: Any, B: Any, Q: Any, R: Any = None) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Linear-quadratic regulator, in python-control's order and conventions.

    ``K, X, E = lqr(A, B, Q, R)`` (or ``lqr(sys, Q, R)`` with a system that has ``.A`` and
    ``.B``) designs ``u = -K x`` for ``xdot = A x + B u`` minimising
    ``integral x' Q x + u' R u dt``, as ``control.lqr`` returns ``(K, S, E)``.

    Args:
        A: n x n. B: n x m (a 1-D B is one input column). Q: n x n symmetric positive
            semidefinite. R: m x m symmetric positive definite (a scalar for one input).

    Returns:
        ``K`` (m x n gain), ``X`` (n x n stabilising solution of the continuous algebraic
        Riccati equation), ``E`` (closed-loop eigenvalues of ``A - B K``, complex, sorted by
        real then imaginary part).

    Raises:
        DataError: a NaN or infinite entry.
        ValueError: wrong shapes, Q or R not symmetric or definite, ``(A, B)`` not stabilisable.
    """
    if R is None:
        if not (hasattr(A, "A") and hasattr(A, "B")):
            raise TypeError("lqr(A, B, Q, R) or lqr(sys, Q, R): R is missing")
        A, B, Q, R = A.A, A.B, B, Q
    return _codesign.lqr(
        _matrix("A", A), _matrix("B", B, column=True), _matrix("Q", Q), _matrix("R", R)
    )


def components(
    cls: Optional[str] = None,
    *,
    angular: bool = False,
    library: Union[str, "os.PathLike[str]", None] = None,
) -> Dict[str, Any]:
    """The component library, as ``codesign components --json``.

    Args:
        cls: a portrait class (``"spiral"``, ``"centre"``, ``"star"``, ``"improper"``,
            ``"node"``, ``"saddle"``): return the components that can render it, best first
            (``--class``).
        angular: with ``cls``, the DoF is angular (rotational components first).
        library: a user component library (TOML) that extends the embedded one.

    Returns:
        ``{"components": [...], "warnings": [...]}`` or, with ``cls``,
        ``{"class", "angular", "suggestions"}``. The library's warnings (declared classes the
        law does not render) are also issued as Python warnings.

    Raises:
        ProblemError: the library file is missing or invalid.
        ValueError: an unknown class.
    """
    doc, warns = _codesign.components(cls, angular=angular, library=library)
    for w in warns:
        warnings.warn(w, stacklevel=2)
    return doc


def check(problem: Problem) -> Dict[str, Any]:
    """Validate a problem (a path or a dict) without simulating, as ``codesign check``.

    Returns:
        What the tool reports: ``name``, ``plant`` (its kind), ``states``, ``dofs``,
        ``controller`` (``"lqr"`` or ``"given-gains"``), ``disturbances``, ``trials``,
        ``studies``.

    Raises:
        ProblemError: the problem is missing or invalid (the message names file, line and key).
    """
    return _codesign.check(problem)


def linearise(problem: Problem) -> Dict[str, Any]:
    """The plant's linearisation at its operating point, as ``codesign linearise --json``.

    ``x' ~ A (x - x0) + B (u - u0)`` about the equilibrium state ``x0`` (a URDF robot's
    operating point with zero velocity) and the feed-forward ``u0`` that holds it there (the
    gravity torque of the actuated joints; zeros for the other plant kinds).

    Returns:
        ``states`` and ``inputs`` (names), ``a`` and ``b`` (numpy arrays), ``u0`` and
        ``operating_point`` (numpy vectors).

    Raises:
        ProblemError: the problem is missing or invalid.
    """
    doc = _codesign.linearise(problem)
    for key in ("a", "b", "u0", "operating_point"):
        doc[key] = np.asarray(doc[key], dtype=float)
    return doc
