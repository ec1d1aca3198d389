"""The perception cache's clean-up of interrupted writes, under processes that share a cache folder."""
import os
import time
from pathlib import Path

from cqp_env.perception.cache import STALE_SECONDS, remove_stale_temporaries


def test_stale_temporaries_go_and_fresh_ones_stay(tmp_path):
    stale, fresh = tmp_path / ".frame_000001.npz.abc.tmp", tmp_path / ".manifest.json.def.tmp"
    kept = tmp_path / "frame_000000.npz"
    for path in (stale, fresh, kept):
        path.write_bytes(b"x")
    old = time.time() - STALE_SECONDS - 5
    os.utime(stale, (old, old))
    remove_stale_temporaries(tmp_path)
    assert not stale.exists() and fresh.exists() and kept.exists()


def test_a_temporary_renamed_by_another_process_meanwhile_is_no_error(tmp_path, monkeypatch):
    """Another worker's write finishing between the listing and the age check (the file is gone by then) once
    stopped a whole `tune-learners` run with FileNotFoundError."""
    gone = tmp_path / ".manifest.json.xyz.tmp"  # listed, then renamed away before its age is read
    stale = tmp_path / ".frame_000002.npz.uvw.tmp"
    stale.write_bytes(b"x")
    old = time.time() - STALE_SECONDS - 5
    os.utime(stale, (old, old))
    monkeypatch.setattr(Path, "glob", lambda self, pattern: iter([gone, stale]))
    remove_stale_temporaries(tmp_path)
    assert not stale.exists()
