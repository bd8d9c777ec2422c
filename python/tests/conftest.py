"""What the package's tests share: the CLI binary they check records against."""
import os
import subprocess

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def binary():
    """The CLI, built if this checkout has none yet."""
    path = os.path.join(ROOT, "target", "release", "normfit")
    if not os.path.exists(path):
        subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=ROOT, check=True)
    return path
