"""The scripts' JSON outputs against their one definition, data/script_outputs.json:
scriptlib.write_json refuses what departs from it, and the committed outputs conform."""
import json
import os
import sys

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "scripts"))
import scriptlib  # noqa: E402

COMMITTED = [("check_gplearn", "fits/measurements/check_gplearn.json"),
             ("compare_engines", "fits/measurements/compare_engines.json"),
             ("furnace_render", "fits/measurements/furnace_render.json"),
             ("srbench", "fits/measurements/srbench/srbench.json")]


@pytest.mark.parametrize("name,path", COMMITTED)
def test_committed_outputs_conform_to_the_schema(name, path):
    with open(os.path.join(ROOT, path)) as fh:
        scriptlib.check_output(name, json.load(fh))


def test_a_missing_key_is_refused_with_its_path():
    with pytest.raises(ValueError, match=r"\$\.runs\[0\]: missing key 'engine'"):
        scriptlib.check_output("compare_engines", {"task": "t", "runs": [{"population_size": 3}]})


def test_a_value_of_another_type_is_refused():
    row = {"engine": "normfit", "population_size": 300, "generations": 10, "max_time": None,
           "wall_s": "fast", "val_r2": None, "val_max_energy_error": None}
    with pytest.raises(ValueError, match=r"wall_s: expected number"):
        scriptlib.check_output("compare_engines", {"task": "t", "runs": [row]})
    row["wall_s"] = True
    with pytest.raises(ValueError, match=r"wall_s: expected number"):
        scriptlib.check_output("compare_engines", {"task": "t", "runs": [row]})


def test_write_json_writes_nothing_when_the_check_fails(tmp_path):
    out = tmp_path / "srbench.json"
    with pytest.raises(ValueError):
        scriptlib.write_json(str(out), "srbench", {"problems": "all"})
    assert list(tmp_path.iterdir()) == []
    good = {"problems": "all", "seeds": 1, "exp": False, "summary": []}
    scriptlib.write_json(str(out), "srbench", good)
    assert json.loads(out.read_text()) == good
    assert [p.name for p in tmp_path.iterdir()] == ["srbench.json"]
