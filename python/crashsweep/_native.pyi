"""Type stubs of the extension module `crashsweep._native` (python/src/). The public API is
the package's Python layer (`crashsweep.Model`, `crashsweep.sweep`, ...), which wraps these."""

from os import PathLike
from typing import Callable, List, Optional, Tuple, Union

__version__: str
PAPER_TOML: str

class ConfigError(ValueError):
    """Bad input: `str(e)` names the file, the key and what is wrong."""

    source: str
    key: str
    problem: str

class BackendError(RuntimeError):
    """The backend failed or could not be opened."""

class NativeModel:
    backend: str
    notice: Optional[str]
    source: str
    def __init__(
        self,
        config: Optional[Union[str, PathLike[str]]],
        sets: List[str],
        backend: str,
        adapter: Optional[str],
        precision: str,
    ) -> None: ...
    def cases(self) -> List[Tuple[int, str]]: ...
    def config_toml(self) -> str: ...
    def inputs(self) -> List[Tuple[str, str, float, float, str, float]]: ...
    def outputs(self) -> List[Tuple[str, str, str]]: ...
    def evaluate(
        self,
        x: bytes,
        names: List[str],
        cases: bytes,
        progress: Optional[Callable[[int, int], None]] = None,
    ) -> Tuple[bytes, bytes, List[Tuple[int, str]]]: ...
    def run(
        self, case: int, sets: List[str], names: List[str], values: bytes
    ) -> Tuple[List[float], int, List[str], bytes, str]: ...

def status_name(status: int) -> str: ...

Finished = Tuple[str, int, int, str, str]

def run_sweep(config: str, out: str, backend: Optional[str], precision: str) -> Finished: ...
def run_sensitivity(config: str, out: str, backend: Optional[str], precision: str) -> Finished: ...
def run_calibration(config: str, out: str, backend: Optional[str], precision: str) -> Finished: ...
def save_output(src: str, dest: str, kind: str, force: bool) -> str: ...
def verify(n: int, seed: int, config: Optional[str], sets: List[str], reference: str) -> Tuple[bool, str]: ...
def devices() -> List[Tuple[str, str, str, str, bool]]: ...
