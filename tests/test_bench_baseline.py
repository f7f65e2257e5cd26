"""`hil bench --baseline REV`: the revision's temporary worktree comes and goes."""

from __future__ import annotations

import subprocess

from hil.bench_baseline import ROOT, worktree


def _worktrees() -> str:
    return subprocess.run(["git", "-C", str(ROOT), "worktree", "list", "--porcelain"],
                          capture_output=True, text=True, check=True).stdout


def test_the_baseline_worktree_is_the_revision_and_is_removed_after():
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True,
                          text=True, check=True).stdout.strip()
    with worktree("HEAD") as (path, commit):
        assert commit == head
        assert (path / "hil" / "orchestrate.py").exists()
        got = subprocess.run(["git", "-C", str(path), "rev-parse", "HEAD"],
                             capture_output=True, text=True, check=True).stdout.strip()
        assert got == head
        assert str(path) in _worktrees()
    assert not path.exists()
    assert str(path) not in _worktrees()
