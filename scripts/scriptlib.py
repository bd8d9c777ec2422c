"""What every script of `scripts/` shares: the repository root, the normfit binary they drive,
and CSV files of floats written so that they parse back exactly.

The binary is `$NORMFIT_BIN` when set (another build, e.g. a copy a rebuild cannot replace
mid-run), else this checkout's release build, brought up to date with `cargo build --release`
first (a no-op when it is current), so a script never drives a stale binary.
"""
import functools
import os
import subprocess

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))


@functools.lru_cache(maxsize=None)
def normfit_binary():
    """The path of the normfit binary to drive (see the module's doc)."""
    exe = os.environ.get("NORMFIT_BIN")
    if exe:
        if not os.access(exe, os.X_OK):
            raise SystemExit(f"NORMFIT_BIN={exe!r} is not an executable file")
        return exe
    subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=ROOT, check=True)
    return os.path.join(ROOT, "target", "release", "normfit")


def write_csv(path, header, rows):
    """A CSV with `header` and `rows` of numbers, each written as Python's repr of its float
    (the shortest text that parses back to the same double)."""
    with open(path, "w") as fh:
        fh.write(",".join(header) + "\n")
        for row in rows:
            fh.write(",".join(repr(float(v)) for v in row) + "\n")
