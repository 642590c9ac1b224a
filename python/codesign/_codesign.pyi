"""Type stubs of the native module (python/src/*.rs). Use the wrappers in ``codesign``."""

import os
from typing import Any, Dict, List, Mapping, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

class ProblemError(ValueError):
    """A problem file (or dict) or component library is invalid; the message is the tool's."""

    file: str
    line: Optional[int]
    column: Optional[int]
    key: Optional[str]
    message: str

class DataError(ValueError):
    """Arrays or data that cannot be fitted (NaN, lengths differ, too few samples, ...)."""

_Problem = Union[str, os.PathLike[str], Mapping[str, Any]]
_F64 = npt.NDArray[np.float64]

def run(
    problem: _Problem,
    *,
    jobs: Optional[int] = None,
    out: Union[str, os.PathLike[str], None] = None,
) -> Tuple[Dict[str, Any], str, str]: ...
def fit(
    t: _F64,
    q: _F64,
    qdot: Optional[_F64] = None,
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
) -> Tuple[Dict[str, Any], _F64, _F64, _F64, Dict[str, Tuple[_F64, _F64]]]: ...
def lqr(
    a: _F64, b: _F64, q: _F64, r: _F64
) -> Tuple[_F64, _F64, npt.NDArray[np.complex128]]: ...
def components(
    cls: Optional[str] = None,
    *,
    angular: bool = False,
    library: Union[str, os.PathLike[str], None] = None,
) -> Tuple[Dict[str, Any], List[str]]: ...
def check(problem: _Problem) -> Dict[str, Any]: ...
def linearise(problem: _Problem) -> Dict[str, Any]: ...
def _panic_for_tests(message: str) -> None: ...
