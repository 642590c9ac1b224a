"""A phase portrait with its fitted templates (matplotlib: ``pip install codesign[plot]``)."""

from __future__ import annotations

from typing import Any, Iterable, Optional

from ._results import FitResult


def plot_portrait(
    result: FitResult,
    ax: Any = None,
    *,
    families: Optional[Iterable[str]] = None,
    whole_record: bool = False,
) -> Any:
    """Plot a fitted phase portrait (q, qdot) with each family's fitted template.

    Args:
        result: a :class:`FitResult` from :func:`codesign.fit`.
        ax: matplotlib Axes to draw on (default: a new figure's).
        families: the template families to draw (default: all fitted); the decided class is
            drawn bold, the others dashed, each labelled with its cost C (eq 5).
        whole_record: also draw the record outside the fit window (light grey).

    Returns:
        The Axes.
    """
    try:
        import matplotlib.pyplot as plt
    except ImportError:
        raise ImportError(
            "codesign.plot_portrait needs matplotlib: pip install codesign[plot]"
        ) from None
    if not isinstance(result, FitResult):
        raise TypeError(
            f"plot_portrait: expected a result of codesign.fit, not {type(result).__name__}"
        )
    if ax is None:
        _, ax = plt.subplots()
    w = result.window
    if whole_record:
        ax.plot(result.q, result.qdot, color="0.8", lw=1, label="record")
    ax.plot(result.q[w], result.qdot[w], color="black", lw=1.5, label="data (fit window)")
    best = result["best"]
    names = list(result.templates) if families is None else list(families)
    for name in names:
        if name not in result.templates:
            raise ValueError(
                f"plot_portrait: no fitted template {name!r} "
                f"(fitted: {', '.join(result.templates)})"
            )
        qh, qdh = result.templates[name]
        cost = result["costs"].get(name)
        label = f"{name} (C = {cost:.4g})" if cost is not None else name
        if name == best:
            ax.plot(qh, qdh, lw=2.5, label=label + ", decided")
        else:
            ax.plot(qh, qdh, lw=1, ls="--", label=label)
    name = result["input"].get("q", "q")
    converted = bool(result["input"].get("preparation", {}).get("degrees"))
    ax.set_xlabel(f"q ({name}, in rad)" if converted else f"q ({name})")
    ax.set_ylabel("qdot (rad/s)" if converted else "qdot (per s)")
    ax.set_title(f"phase portrait: {best} ({result['rule']})")
    ax.legend(fontsize="small")
    return ax
