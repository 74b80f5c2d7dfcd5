"""Progress of long calls: a callback, shown as a tqdm bar when tqdm is installed."""

from __future__ import annotations

from typing import Callable, Optional, Union

#: ``None``: a bar when tqdm is installed and the rows are many; ``False``: none; ``True``: a
#: bar; a callable: ``progress(done, total)``.
ProgressArg = Union[None, bool, Callable[[int, int], None]]

#: Rows from which `progress=None` shows a bar (fewer take well under a second or two).
BAR_FROM_ROWS = 2048


def _tqdm():
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return None
    return tqdm


class Progress:
    """A context: the user's callback, a tqdm bar, or nothing, closed whatever happens."""

    def __init__(self, progress: ProgressArg, total: int, what: str) -> None:
        self.callback: Optional[Callable[[int, int], None]] = None
        self.bar = None
        if callable(progress) and not isinstance(progress, bool):
            self.callback = progress
        elif progress is True or (progress is None and total >= BAR_FROM_ROWS):
            tqdm = _tqdm()
            if tqdm is not None:
                self.bar = tqdm(total=total, desc=what, unit="row")

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        if self.bar is not None:
            self.bar.close()

    def update(self, done: int, total: int) -> None:
        if self.callback is not None:
            self.callback(done, total)
        if self.bar is not None:
            self.bar.update(done - self.bar.n)


def progress_callback(p: Progress) -> Optional[Callable[[int, int], None]]:
    """What the engine calls after every chunk (None: nothing to tell)."""
    if p.callback is None and p.bar is None:
        return None
    return p.update
