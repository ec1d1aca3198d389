"""`cqp-env reproduce --chapter 3 --real`: frames named twice are counted once (the scanned one), the table follows the
simulated schema plus frame names and both F1s, and the searched weight comes from the training frames only.
Simulated sources stand in for real ones here (the command takes any labelled source); the real run is in the docs."""
import json
from types import SimpleNamespace

import numpy as np
import pytest

from cqp_env.cli import main
from cqp_env.reproduce.chapter3 import real as chapter3_real
from cqp_env.reproduce.chapter3.inference import TABLE_METHODS

REAL = "synthetic:drive-0093?frames=2&seed=2000&resolution=2.0"
TRAIN = "synthetic:drive-0048?frames=2&seed=1000&resolution=2.0"


class _Source:
    def __init__(self, identity, names, scanned):
        self.identity, self.names, self.scanned = identity, names, scanned

    def __len__(self):
        return len(self.names)

    def frame(self, i):
        return SimpleNamespace(points=np.zeros((5 if self.scanned else 0, 4)))


def test_a_frame_named_twice_is_taken_from_the_source_with_a_scan(monkeypatch):
    sources = {"kitti:a": _Source("a", ["00_000000", "09_000010"], False),
               "kitti:b": _Source("b", ["00_000000"], True)}
    monkeypatch.setattr(chapter3_real, "open_source", lambda spec: sources[spec])
    frames = chapter3_real.collect_frames(["kitti:a", "kitti:b"])
    assert [(f.name, f.spec, f.scanned) for f in frames] == [("00_000000", "kitti:b", True),
                                                             ("09_000010", "kitti:a", False)]
    frames = chapter3_real.collect_frames(["kitti:b", "kitti:a"])
    assert frames[0].spec == "kitti:b"


@pytest.fixture(scope="module")
def real_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("real")
    markdown = chapter3_real.reproduce(out, [REAL, REAL], TRAIN, cache_dir=out / ".cache", grid=(1.0, 0.25),
                                       progress=False)
    return out, markdown


def test_real_table_schema_and_both_f1s(real_run):
    out, markdown = real_run
    table = json.loads((out / "chapter3-real" / "table_3_2.json").read_text())
    assert len(table["frame_names"]) == len(set(table["frame_names"])) == 2  # the source given twice counts once
    assert set(table["methods"]) == set(TABLE_METHODS) == set(table["searched"])  # both frames have scans
    for protocol in ("methods", "searched"):
        for method, row in table[protocol].items():
            for key in ("precision", "recall", "accuracy", "f1", "f1_interval", "f1_thesis", "pixel_accuracy"):
                assert isinstance(row[key], float), (protocol, method, key)
            assert row["frames"] == 2 and row["thesis"]["f1_thesis"] > 0
    weights = {m: row["pairwise_weight"] for m, row in table["searched"].items()}
    assert weights["cqp"] == weights["hop"] == weights["qp"] and set(weights.values()) <= {1.0, 0.25}
    curves = table["searched_on"]["curves"]["qp"]
    assert weights["qp"] == max((1.0, 0.25), key=lambda w: (curves[f"{w:g}"], -abs(np.log(w))))
    assert "F1 (3.2)" in markdown and "pixel accuracy" in markdown and "QP's searched weight" in markdown


def test_real_run_resumes_from_its_frame_files(real_run):
    out, _ = real_run
    files = sorted((out / "chapter3-real" / ".frames").rglob("*.json"))
    before = {p: p.stat().st_mtime_ns for p in files}
    chapter3_real.reproduce(out, [REAL], TRAIN, cache_dir=out / ".cache", grid=(1.0, 0.25), progress=False)
    assert {p: p.stat().st_mtime_ns for p in files} == before


def test_real_needs_chapter_3_and_a_readable_source(tmp_path, capsys):
    assert main(["reproduce", "--chapter", "4", "--real", REAL, "--out", str(tmp_path)]) == 2
    assert "--chapter 3" in capsys.readouterr().err
    assert main(["reproduce", "--chapter", "3", "--real", "nosuch:x", "--out", str(tmp_path)]) == 2
    assert "unknown kind" in capsys.readouterr().err


def test_without_train_only_the_unit_table_is_made_and_says_why(real_run):
    out, _ = real_run
    markdown = chapter3_real.reproduce(out / "untrained", [REAL], None, cache_dir=out / ".cache", progress=False)
    table = json.loads((out / "untrained" / "chapter3-real" / "table_3_2.json").read_text())
    assert table["searched"] == {} and "no --train" in table["searched_note"] and "no --train" in markdown
    assert set(table["methods"]) == set(TABLE_METHODS) and "shipped" in table["pLDA"]
