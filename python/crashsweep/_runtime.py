"""A private runtime directory for Mesa's Vulkan drivers, as the binary gives them one."""

import atexit
import os
import shutil
import tempfile


def ensure_runtime_dir() -> None:
    """Mesa's drivers (lavapipe among them) print "XDG_RUNTIME_DIR is invalid or not set" on
    every device they open when the variable is missing (CI, containers, cron), which reads
    like a failure: before a GPU backend opens, give them a private directory (mode 0700,
    removed at exit) unless the environment has a working one."""
    current = os.environ.get("XDG_RUNTIME_DIR")
    if current and os.path.isdir(current):
        return
    path = tempfile.mkdtemp(prefix="crashsweep-runtime-")
    os.environ["XDG_RUNTIME_DIR"] = path
    atexit.register(shutil.rmtree, path, True)
