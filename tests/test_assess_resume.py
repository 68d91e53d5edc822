"""An interrupted `vphri assess` resumes from its finished runs (studies/assess/resume.py): the same command
again keeps them, runs only the rest, and writes the outputs an uninterrupted assessment writes; the kept runs
are removed once the outputs are written; a run whose scenario changed is not taken from them."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from vphri_mj.scenario.resolve import load_resolved
from vphri_mj.studies.assess.resume import Kept, RunStore, runs_directory
from vphri_mj.studies.assess.write import write_assessment

DATA = Path(__file__).resolve().parent / "data"
#: assessment.json's keys that say when and where it was written, not what it found.
WHEN = ("started", "finished", "wall_time_s", "output", "command", "runs_in_process", "model_file", "git")


def _what(doc):
    if isinstance(doc, dict):
        return {k: _what(v) for k, v in doc.items() if not any(w in k for w in WHEN)}
    if isinstance(doc, list):
        return [_what(v) for v in doc]
    return doc


def test_a_kept_run_is_found_only_for_the_same_key_and_scenario(tmp_path):
    cfg = load_resolved(DATA / "place.toml").config
    store = RunStore(tmp_path / "out")
    record = {"key": "A:1,1", "valid": True, "x": float("nan"), "y": [1.5, None]}
    store.put("A:1,1", cfg, record)
    assert runs_directory(tmp_path / "out") == tmp_path / ".out.runs" and store.path.is_dir()
    again = RunStore(tmp_path / "out")
    kept = again.get("A:1,1", cfg)
    assert isinstance(kept, Kept) and kept.done() and kept.result()["y"] == [1.5, None] and again.kept == 1
    assert again.get("A:1,0.5", cfg) is None  # another run
    changed = dataclasses.replace(cfg, timestep=cfg.timestep / 2)
    assert again.get("A:1,1", changed) is None  # the same run of a changed scenario: run again
    (again.path / RunStore.name("A:1,1", cfg)).write_text('{"key": "A:1')  # cut short by a crash
    assert again.get("A:1,1", cfg) is None
    again.remove()
    assert not again.path.exists()


def test_an_interrupted_assessment_keeps_its_finished_runs_and_says_so(tmp_path, monkeypatch, capsys):
    """Ctrl-C after one run: no output directory, the run kept beside it, and stderr says how to resume."""
    from vphri_mj.studies.assess import write as W

    cfg = load_resolved(DATA / "place.toml").config

    def one_run_then_ctrl_c(cfg, *, runner, **kw):
        runner.record(cfg, "A", (1.0, 1.0))
        raise KeyboardInterrupt

    monkeypatch.setattr(W, "assess", one_run_then_ctrl_c)
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        write_assessment(cfg, out, cases=("A",), tol=0.25)
    assert not out.exists() and len(list(runs_directory(out).glob("*.json"))) == 1
    assert f"1 finished runs kept in {runs_directory(out)}: the same command resumes" in capsys.readouterr().err


@pytest.mark.slow
def test_a_resumed_assessment_writes_the_outputs_of_an_uninterrupted_one(tmp_path, monkeypatch):
    """tests/data/place.toml with its descent at 0.5 m/s, case A, to 0.25 (a bisection of a few runs): whole
    (its runs kept), then again in another directory with two of them kept: the resumed one uses those two, runs
    the rest, and writes the same segment_speeds.csv, recommended.toml and recommended.script, and the same
    assessment.json but for when and where; its kept runs are removed once it has written them."""
    script = (DATA / "place.script").read_text()  # the descent fast enough to be searched (test_assess_program)
    (tmp_path / "place.script").write_text(script.replace("movel(place, a=1.2, v=0.25)", "movel(place, a=2.5, v=0.5)"))
    (tmp_path / "place.toml").write_text((DATA / "place.toml").read_text())
    cfg = load_resolved(tmp_path / "place.toml").config
    monkeypatch.setattr(RunStore, "remove", lambda self: None)
    whole, doc, _ = write_assessment(cfg, tmp_path / "whole", cases=("A",), tol=0.25)
    monkeypatch.undo()
    runs = sorted(runs_directory(whole).glob("*.json"))
    assert len(runs) == doc["runs"] > 2
    out = tmp_path / "resumed"
    runs_directory(out).mkdir()
    for f in runs[:2]:
        (runs_directory(out) / f.name).write_bytes(f.read_bytes())
    said: list[str] = []
    out, again, _ = write_assessment(cfg, out, cases=("A",), tol=0.25, progress=said.append)
    assert said[0].startswith("resuming: 2 finished runs kept in")
    assert sum(m.endswith("(kept from before)") for m in said) == 2 and again["runs"] == doc["runs"]
    assert not runs_directory(out).exists()
    for name in ("segment_speeds.csv", "recommended.toml", "recommended.script"):
        assert (out / name).read_bytes() == (whole / name).read_bytes(), name
    assert _what(json.loads((out / "assessment.json").read_text())) == _what(doc) == _what(again)
