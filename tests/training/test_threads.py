"""Training threads: the CPUs granted (affinity mask, cgroup quota)."""

import pytest

from boxmap.errors import BoxMapError
from boxmap.training import threads


def test_auto_takes_the_cpus_granted(monkeypatch):
    monkeypatch.setattr(threads, "available_cpus", lambda: 4)
    assert threads.training_threads("auto") == threads.training_threads(None) == 4
    assert threads.training_threads(2) == 2
    for bad in (0, -1, "many"):
        with pytest.raises(BoxMapError, match="torch_threads"):
            threads.training_threads(bad)


def test_a_cgroup_quota_caps_the_affinity_mask(monkeypatch, tmp_path):
    f = tmp_path / "cpu.max"
    f.write_text("150000 100000\n")
    monkeypatch.setattr(threads, "CGROUP_FILES", (f, tmp_path / "none"))
    monkeypatch.setattr(threads.os, "sched_getaffinity", lambda pid: set(range(64)))
    assert threads.cgroup_cpus() == 1.5 and threads.available_cpus() == 1
    f.write_text("max 100000\n")
    assert threads.cgroup_cpus() is None and threads.available_cpus() == 64
