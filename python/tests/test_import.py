"""Import on an older CPU raises ImportError with the rebuild command (never SIGILL); the
public names carry docstrings and type hints."""

import inspect
import os
import shutil
import subprocess
import sys

import pytest

import crashsweep


def test_an_older_cpu_gets_an_import_error_with_the_rebuild_command():
    qemu = shutil.which("qemu-x86_64")
    if qemu is None:
        if os.environ.get("CRASHSWEEP_REQUIRE_QEMU") == "1":
            pytest.fail("CRASHSWEEP_REQUIRE_QEMU=1 and no qemu-x86_64")
        print("SKIP: no qemu-x86_64 (apt-get install qemu-user)")
        return
    # Nehalem: SSE4.2, no AVX. The extension is checked before numpy or pandas load.
    code = "import crashsweep"
    p = subprocess.run([qemu, "-cpu", "Nehalem", sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 1, (p.returncode, p.stderr)
    assert "ImportError: this crashsweep was built for x86-64-v3" in p.stderr
    assert 'RUSTFLAGS="-C target-cpu=x86-64" pip install ./python' in p.stderr
    # The same interpreter on a CPU with the extensions imports it.
    p = subprocess.run([qemu, "-cpu", "Haswell", sys.executable, "-c", "import crashsweep._native"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr


def test_every_public_name_has_a_docstring_and_its_functions_type_hints():
    for name in crashsweep.__all__:
        obj = getattr(crashsweep, name)
        if name in ("__version__", "FIRST_CLASS"):
            continue
        assert inspect.getdoc(obj), name
        if inspect.isfunction(obj):
            hints = inspect.signature(obj)
            assert all(p.annotation is not inspect.Parameter.empty for p in hints.parameters.values()), name
            assert hints.return_annotation is not inspect.Signature.empty, name
    for method in ("evaluate", "run"):
        f = getattr(crashsweep.Model, method)
        assert "Raises" in crashsweep.Model.__doc__ and inspect.getdoc(f)
        assert inspect.signature(f).return_annotation is not inspect.Signature.empty
    text = subprocess.run([sys.executable, "-c", "import crashsweep; help(crashsweep.Model)"],
                          capture_output=True, text=True, env={**os.environ, "PAGER": "cat"}).stdout
    assert "evaluate(self, X" in text and "ConfigError" in text and "f32" in text
