"""Result wrappers: dicts equal to the command-line tool's JSON, carrying a little more."""

from __future__ import annotations

import io
from typing import Any, Dict, Mapping, Optional, Tuple

import numpy as np


class RunResult(dict):
    """The result of :func:`codesign.run`: a dict equal to ``codesign run --json``.

    Also carries the report's CSV tables as text: ``sweep_csv`` (a line per sweep row and
    disturbance) and ``trials_csv`` (a line per trial of the baseline, every sweep value and the
    optimum). :meth:`to_frames` reads them into pandas DataFrames.
    """

    def __init__(
        self, doc: Mapping[str, Any] = {}, *, sweep_csv: str = "", trials_csv: str = ""
    ) -> None:
        super().__init__(doc)
        self.sweep_csv = sweep_csv
        self.trials_csv = trials_csv

    def to_frames(self) -> Dict[str, Any]:
        """``{"sweep": DataFrame, "trials": DataFrame}`` (needs pandas)."""
        return to_frames(self)


class FitResult(dict):
    """The result of :func:`codesign.fit`: a dict equal to ``codesign fit --json`` for one file.

    Also carries the prepared series that was fitted (``t``, ``q``, ``qdot``: radians where
    converted, equilibrium subtracted, velocity measured or estimated), the fit window as a
    ``slice`` of them (``window``), and ``templates``: ``{family: (qhat, qhatdot)}``, each
    family's fitted template over the window, for :func:`codesign.plot_portrait`.
    """

    def __init__(
        self,
        doc: Mapping[str, Any] = {},
        *,
        t: Optional[np.ndarray] = None,
        q: Optional[np.ndarray] = None,
        qdot: Optional[np.ndarray] = None,
        templates: Optional[Mapping[str, Tuple[np.ndarray, np.ndarray]]] = None,
    ) -> None:
        super().__init__(doc)
        empty = np.zeros(0)
        self.t = empty if t is None else t
        self.q = empty if q is None else q
        self.qdot = empty if qdot is None else qdot
        w = doc.get("window", {"start_index": 0, "samples": 0})
        self.window = slice(w["start_index"], w["start_index"] + w["samples"])
        self.templates = dict(templates or {})

    def to_frames(self) -> Dict[str, Any]:
        """``{"fits": DataFrame, "portrait": DataFrame}`` (needs pandas)."""
        return to_frames(self)


def _pandas() -> Any:
    try:
        import pandas
    except ImportError:
        raise ImportError(
            "codesign.to_frames needs pandas: pip install pandas (or codesign[pandas])"
        ) from None
    return pandas


def to_frames(result: Any) -> Dict[str, Any]:
    """pandas DataFrames of a result (needs pandas).

    - a :class:`RunResult` (from :func:`codesign.run`): ``"sweep"`` (the report's ``sweep.csv``:
      one row per sweep row and disturbance) and ``"trials"`` (``trials.csv``: one row per
      trial of the baseline, the sweep and the optimum);
    - a :class:`FitResult` (from :func:`codesign.fit`): ``"fits"`` (one row per family: cost C,
      score, converged, weight, parameters; the decided class marked ``best``) and ``"portrait"``
      (``t``, ``q``, ``qdot`` of the prepared series, ``in_window``).

    A ``result.json`` written by the tool has its tables beside it (``sweep.csv``,
    ``trials.csv``): read those with ``pandas.read_csv``.
    """
    pd = _pandas()
    if isinstance(result, RunResult):
        return {
            "sweep": pd.read_csv(io.StringIO(result.sweep_csv)),
            "trials": pd.read_csv(io.StringIO(result.trials_csv)),
        }
    if isinstance(result, FitResult):
        rows = []
        for family, cost in result["costs"].items():
            row: Dict[str, Any] = {
                "family": family,
                "C": cost,
                "score": result["scores"].get(family),
                "converged": result["converged"].get(family),
                "weight": result.get("weights", {}).get(family),
                "best": family == result["best"],
            }
            row.update(result["params"].get(family, {}))
            rows.append(row)
        in_window = np.zeros(len(result.t), dtype=bool)
        in_window[result.window] = True
        portrait = pd.DataFrame(
            {"t": result.t, "q": result.q, "qdot": result.qdot, "in_window": in_window}
        )
        return {"fits": pd.DataFrame(rows), "portrait": portrait}
    raise TypeError(
        "to_frames: expected a result of codesign.run or codesign.fit, "
        f"not {type(result).__name__}"
    )
