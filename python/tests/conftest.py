"""Shared fixtures: the repository, the command-line binary the Python results are compared
with (built by `cargo build --release` or `cargo test --release`), and small configs."""

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
CONFIGS = REPO / "configs"


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def cli():
    """Run the `crashsweep` binary; fails (never skips) when it is not built."""
    exe = Path(os.environ.get("CRASHSWEEP_BIN", REPO / "target" / "release" / "crashsweep"))
    if not exe.is_file():
        pytest.fail(f"{exe}: no crashsweep binary; build it with `cargo build --release`")

    def run(*args, check=True):
        p = subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True)
        if check and p.returncode != 0:
            raise AssertionError(f"crashsweep {' '.join(map(str, args))}: exit {p.returncode}\n{p.stderr}")
        return p

    return run


def write_config(path: Path, text: str) -> Path:
    """A config file whose `base = "paper.toml"` names the repository's."""
    path.write_text(text.replace('base = "paper.toml"', f'base = "{(CONFIGS / "paper.toml").as_posix()}"'))
    return path
