"""What every script of `scripts/` shares: the repository root, the normfit binary they drive,
CSV files of floats written so that they parse back exactly, and the JSON files `normfit report`
reads, checked against their one definition (`data/script_outputs.json`) and written atomically.

The binary is `$NORMFIT_BIN` when set (another build, e.g. a copy a rebuild cannot replace
mid-run), else this checkout's release build, brought up to date with `cargo build --release`
first (a no-op when it is current), so a script never drives a stale binary.
"""
import functools
import json
import os
import subprocess
import tempfile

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


def _schema():
    with open(os.path.join(ROOT, "data", "script_outputs.json")) as fh:
        return json.load(fh)


def check_output(name, obj):
    """Raise ValueError naming the first key of `obj` that departs from output `name` of
    `data/script_outputs.json` (a missing key, or a value of another JSON type)."""
    schema = _schema()
    types = schema["types"]

    def check(value, ty, where):
        if ty.endswith("|null"):
            if value is None:
                return
            ty = ty[:-5]
        ok = {"string": lambda v: isinstance(v, str),
              "number": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool),
              "integer": lambda v: isinstance(v, int) and not isinstance(v, bool),
              "bool": lambda v: isinstance(v, bool)}
        if ty in ok:
            if not ok[ty](value):
                raise ValueError(f"{name}: {where}: expected {ty}, got {value!r:.60}")
        elif ty.startswith("["):
            if not isinstance(value, list):
                raise ValueError(f"{name}: {where}: expected an array")
            for i, v in enumerate(value):
                check(v, ty[1:-1], f"{where}[{i}]")
        elif ty.startswith("{"):
            if not isinstance(value, dict):
                raise ValueError(f"{name}: {where}: expected an object")
            for k, v in value.items():
                check(v, ty[1:-1], f"{where}.{k}")
        else:
            if not isinstance(value, dict):
                raise ValueError(f"{name}: {where}: expected an object ({ty})")
            for key, kty in types[ty].items():
                optional = key.endswith("?")
                key = key.rstrip("?")
                if key not in value:
                    if optional:
                        continue
                    raise ValueError(f"{name}: {where}: missing key {key!r}")
                check(value[key], kty, f"{where}.{key}")

    check(obj, schema["outputs"][name]["root"], "$")


def write_json(path, name, obj):
    """Write `obj` as output `name` of `data/script_outputs.json` to `path`, after checking it
    against that definition; atomically (an exclusive temporary beside it, then a rename)."""
    check_output(name, obj)
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix="." + os.path.basename(path) + ".")
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(obj, fh, indent=1)
            fh.write("\n")
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
