#!/usr/bin/env python3
"""Builds and installs the Python package (python/, PyO3 + maturin) into .venv and runs its tests.

.venv is created from scripts/requirements.txt on first use (as scripts/check_gplearn.py does);
`pip install ./python` compiles the package with the Rust toolchain (about two minutes the first
time). Then `pytest python/tests`. Exits with pytest's status.

Usage: python3 scripts/test_python.py [pytest arguments]
"""
import os
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
VENV = os.path.join(ROOT, ".venv")
PY = os.path.join(VENV, "bin", "python")


def main():
    if not os.path.exists(PY):
        print("test_python: creating .venv with scripts/requirements.txt", file=sys.stderr)
        subprocess.check_call([sys.executable, "-m", "venv", VENV])
    subprocess.check_call([PY, "-m", "pip", "install", "-q", "-r",
                           os.path.join(ROOT, "scripts", "requirements.txt")])
    print("test_python: pip install ./python (builds the extension)", file=sys.stderr, flush=True)
    subprocess.check_call([PY, "-m", "pip", "install", "-q", os.path.join(ROOT, "python")])
    r = subprocess.run([PY, "-m", "pytest", "-q", os.path.join(ROOT, "python", "tests")]
                       + sys.argv[1:], cwd=ROOT)
    sys.exit(r.returncode)


if __name__ == "__main__":
    main()
