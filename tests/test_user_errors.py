"""Every user error from the CLI: exit code 2, a short message naming the problem, no traceback,
and no results left behind (issue 7's table, run in-process for speed; two via a subprocess)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from oopdrake.cli import main

ROOT = Path(__file__).resolve().parents[1]
FREE = str(ROOT / "scenarios" / "free_deployment.yaml")
REFERENCE = ROOT / "reference" / "sid2s_doe_runs.csv"


def _files(tmp: Path) -> dict[str, str]:
    """Bad inputs written into the test folder."""
    contents = {
        "empty.yaml": "",
        "syntax.yaml": "duration_s: [0.1\n",
        "python_tag.yaml": 'dummy: !!python/object/apply:os.system ["true"]\n',
        "duplicate.yaml": "duration_s: 0.01\nduration_s: 0.02\n",
        "design_tag.yaml": f"factors: !!python/name:os.system\nconfigurations: [{FREE}]\n",
        "list.yaml": "- 1\n- 2\n",
        "unknown_key.yaml": "duration_s: 0.01\nairbag: {colour: red}\n",
        "wrong_type.yaml": "duration_s: quick\n",
        "bad_dummy.yaml": "dummy: hiii_10yo\n",
        "design_unknown.yaml": ("factors:\n  A: {field: airbag.nonsense, low: 1, high: 2}\n"
                                f"configurations: [{FREE}]\n"),
        "design_empty.yaml": f"factors: {{}}\nconfigurations: [{FREE}]\n",
        "design_equal.yaml": ("factors:\n  A: {field: airbag.mass_flow_scale, low: 2, high: 2}\n"
                              f"configurations: [{FREE}]\n"),
        "runs_nan.csv": "A,B,y\n1,1,1.0\n2,1,\n1,2,3.0\n2,2,4.0\n",
        "not_utf8.yaml": None,
    }
    for name, text in contents.items():
        if text is None:
            (tmp / name).write_bytes(b"\xff\xfe\x00bad")
        else:
            (tmp / name).write_text(text)
    (tmp / "a_file.txt").write_text("not a folder")
    return {name: str(tmp / name) for name in [*contents, "a_file.txt"]}


CASES = [
    # (id, argv with {placeholders}, words the message must contain)
    ("missing file", ["run", "{tmp}/nope.yaml"], ["nope.yaml", "no such"]),
    ("unreadable file", ["run", "{not_utf8.yaml}"], ["not_utf8.yaml", "cannot read"]),
    ("yaml syntax", ["run", "{syntax.yaml}"], ["syntax.yaml", "YAML syntax error"]),
    ("python tag", ["run", "{python_tag.yaml}"],
     ["python_tag.yaml", "!!python/object/apply:os.system", "line 1", "not allowed"]),
    ("duplicate key", ["run", "{duplicate.yaml}"], ["duplicate.yaml", "duplicate key",
                                                    "line 2"]),
    ("design python tag", ["doe", "{design_tag.yaml}", "--out", "{tmp}/o"],
     ["design_tag.yaml", "!!python/name:os.system", "not allowed"]),
    ("empty file", ["run", "{empty.yaml}"], ["empty.yaml", "empty"]),
    ("list not mapping", ["run", "{list.yaml}"], ["list.yaml", "mapping"]),
    ("unknown key", ["run", "{unknown_key.yaml}"], ["airbag.colour"]),
    ("wrong type", ["run", "{wrong_type.yaml}"], ["duration_s", "number"]),
    ("A out of range", ["run", FREE, "--set", "airbag.mass_flow_scale=0"],
     ["airbag.mass_flow_scale", "outside"]),
    ("A too large", ["run", FREE, "--set", "airbag.mass_flow_scale=80"],
     ["airbag.mass_flow_scale"]),
    ("B out of range", ["run", FREE, "--set", "airbag.strap_length_m=-0.1"],
     ["airbag.strap_length_m"]),
    ("C out of range", ["run", FREE, "--set", "airbag.fabric_permeability=1.5"],
     ["airbag.fabric_permeability"]),
    ("side walls below the straps", ["run", FREE, "--set", "airbag.side_wall_height_m=0.1"],
     ["airbag.side_wall_height_m", "airbag.strap_length_m"]),
    ("duration", ["run", FREE, "--set", "duration_s=-1"], ["duration_s"]),
    ("time step", ["run", FREE, "--set", "plant.time_step=0.01"], ["plant.time_step"]),
    ("unknown dummy", ["run", "{bad_dummy.yaml}"], ["hiii_10yo", "known"]),
    ("--set unknown field", ["run", FREE, "--set", "airbag.nonsense=1"], ["airbag.nonsense"]),
    ("--set malformed", ["run", FREE, "--set", "duration_s"], ["dotted.key=value"]),
    ("--out is a file", ["run", FREE, "--out", "{a_file.txt}"], ["--out", "not a folder"]),
    ("design unknown factor field", ["doe", "{design_unknown.yaml}", "--out", "{tmp}/doe"],
     ["airbag.nonsense"]),
    ("design without factors", ["doe", "{design_empty.yaml}", "--out", "{tmp}/doe"],
     ["factor"]),
    ("design low == high", ["doe", "{design_equal.yaml}", "--out", "{tmp}/doe"],
     ["low", "high"]),
    ("fit missing column", ["fit", str(REFERENCE), "--factor", "A=1.4:9", "--factor",
                            "B=14:50", "--factor", "C=0:0.01", "--response", "no_such"],
     ["no_such"]),
    ("fit NaN response", ["fit", "{runs_nan.csv}", "--factor", "A=1:2", "--factor", "B=1:2",
                          "--response", "y"], ["y"]),
    ("fit low == high", ["fit", str(REFERENCE), "--factor", "A=2:2", "--response",
                         "peak_rib_mm"], ["A"]),
    ("fit malformed --factor", ["fit", str(REFERENCE), "--factor", "A:1.4-9",
                                "--response", "peak_rib_mm"], ["--factor"]),
    ("fit missing runs file", ["fit", "{tmp}/none.csv", "--factor", "A=1:2", "--response",
                               "y"], ["none.csv"]),
]


def _fill(arg: str, tmp: Path, files: dict[str, str]) -> str:
    """Replace {tmp} and {file name} placeholders."""
    for name, path in files.items():
        arg = arg.replace("{" + name + "}", path)
    return arg.replace("{tmp}", str(tmp))


@pytest.mark.parametrize(("argv", "words"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_user_error_exits_2_with_a_short_message_and_no_output(tmp_path, capsys, argv, words):
    files = _files(tmp_path)
    args = [_fill(a, tmp_path, files) for a in argv]
    out_dir = tmp_path / "out"
    if args[0] == "run" and "--out" not in args:
        args += ["--out", str(out_dir)]
    before = set(tmp_path.iterdir())
    assert main(args) == 2
    err = capsys.readouterr().err
    assert 1 <= len(err.strip().splitlines()) <= 3, err
    assert "Traceback" not in err
    for word in words:
        assert word.lower() in err.lower(), (word, err)
    assert set(tmp_path.iterdir()) == before  # nothing written, no results folder


@pytest.mark.parametrize("argv", [["run", "{tmp}/nope.yaml"],
                                  ["run", FREE, "--set", "airbag.fabric_permeability=-1"]])
def test_user_error_from_the_console_has_no_traceback(tmp_path, argv):
    exe = shutil.which("oopdrake")
    cmd = [exe] if exe else [sys.executable, "-m", "oopdrake.cli"]
    proc = subprocess.run([*cmd, *[_fill(a, tmp_path, {}) for a in argv], "--out",
                           str(tmp_path / "out")], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and proc.stderr.startswith("oopdrake: error:")
    assert not (tmp_path / "out").exists()
