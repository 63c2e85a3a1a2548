# Type stubs of keyfit's extension module (python/module.cc). Use the keyfit package, which
# wraps these and documents them (keyfit/__init__.py).
from typing import Any, Dict, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

__version__: str

class Error(Exception):
    status: int
    message: str
    report: Optional[Dict[str, Any]]

class OutsideToleranceError(Error): ...
class UsageError(Error): ...
class InputError(Error): ...
class WriteError(Error): ...
class UnsupportedError(Error): ...

class Skeleton:
    names: List[str]
    parents: List[int]
    end_sites: List[bool]
    offsets: npt.NDArray[np.float64]
    rotation_orders: List[str]
    channels: List[List[str]]
    def __len__(self) -> int: ...

class Source:
    path: str
    format: str
    times: npt.NDArray[np.float64]
    values: npt.NDArray[np.float64]
    channels: List[Dict[str, str]]
    frame_time: float
    length_unit: str
    notes: List[str]
    skeleton: Optional[Skeleton]

class Fitted:
    report: str
    notes: List[str]
    written: List[str]
    has_keys: bool
    channels: List[Dict[str, Any]]
    source: Optional[Source]
    def evaluate(self, times: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]: ...
    def bake_times(self, frame_time: float, start: Optional[float],
                   end: Optional[float]) -> npt.NDArray[np.float64]: ...
    def write(self, path: str, frame_time: float, start: Optional[float],
              end: Optional[float]) -> "Fitted": ...

def read(path: str, frame_time: float, skeleton: str, animation: str, take: str) -> Source: ...
def from_arrays(times: npt.NDArray[np.float64], values: npt.NDArray[np.float64],
                names: List[str], skeleton: Optional[Skeleton], frame_time: float,
                name: str) -> Source: ...
def fit_path(path: str, output: str, options: Dict[str, Any]) -> Fitted: ...
def fit_source(source: Source, output: str, options: Dict[str, Any]) -> Fitted: ...
def verify(source: str, keys: str, options: Dict[str, Any]) -> Tuple[bool, str]: ...
def fit_option_names() -> List[str]: ...
def verify_option_names() -> List[str]: ...
