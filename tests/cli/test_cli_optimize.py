"""``hybridpm optimize``: output, files, exit codes."""

from __future__ import annotations

import csv
import json
from pathlib import Path

from hybridpm.cli.main import main
from hybridpm.io.ikd import read_ikd

SMALLEST = Path(__file__).resolve().parents[2] / "assets" / "tasks" / "smallest.json"
FAST = ["--population", "12", "--generations", "4", "--workers", "1"]


def test_json_output_has_the_front_in_mm_and_the_run_figures(capsys):
    assert main(["optimize", str(SMALLEST), *FAST, "--seed", "2", "--json"]) == 0
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    for key in ("pareto", "evaluations", "feasible_fraction", "workers", "seconds"):
        assert key in out
    assert out["evaluations"] == 48 and out["workers"] == 1
    first = out["pareto"][0]
    assert set(first["design"]) == {
        "inner_radius",
        "outer_radius",
        "stroke",
        "platform_inner_radius",
        "platform_outer_radius",
    }
    assert first["design"]["stroke"] == 2000.0 and first["feasible"] is True
    assert set(first["objectives"]) == {"footprint", "conditioning"}
    assert "optimize [" in captured.err and "48/48 designs" in captured.err


def test_out_writes_the_front_the_plot_and_loadable_designs(tmp_path, capsys):
    assert main(["optimize", str(SMALLEST), *FAST, "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "Pareto front" in text and f"wrote {tmp_path / 'front.csv'}" in text
    rows = list(csv.DictReader(open(tmp_path / "front.csv")))
    assert rows and float(rows[0]["footprint"]) == float(rows[0]["outer_radius"])
    assert (tmp_path / "pareto.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    record = read_ikd(tmp_path / "designs" / "design_01.ikd")
    assert record.inner_radius == float(rows[0]["inner_radius"]) and len(record.samples) == 1


def test_an_unsatisfiable_task_exits_1_naming_the_requirement(tmp_path, capsys):
    task = json.loads(SMALLEST.read_text())
    task["poses"] = [[0, 0, 4500, 0, 0, 0]]
    path = tmp_path / "far.json"
    path.write_text(json.dumps(task))
    assert main(["optimize", str(path), *FAST]) == 1
    err = capsys.readouterr().err
    assert "no design in the bounds satisfies the task: reachability fails most often" in err


def test_a_malformed_task_exits_2_naming_the_field(tmp_path, capsys):
    path = tmp_path / "bad.json"
    path.write_text(
        '{"poses": [], "variables": {"inner_radius": [1, 2]}, "objectives": ["footprint"]}'
    )
    assert main(["optimize", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hybridpm: error: poses:") and err.count("\n") == 1
    assert main(["optimize", str(SMALLEST), "--workers", "2", "--scheduler", "tcp://x:1"]) == 2
