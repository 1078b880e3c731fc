"""How many torch threads the training process runs: the CPUs it may use.

torch sizes its thread pool from the CPUs it sees, not from the ones a container or a scheduler grants (the
affinity mask and a cgroup CPU quota); a process whose intra-op threads outnumber its cores waits on
descheduled threads at every parallel region. Counting the data workers against it cost more than it
saved on 2 cores (docs/results.md): the streaming worker idles most of the time.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import torch

from boxmap.errors import BoxMapError

CGROUP_FILES = (Path("/sys/fs/cgroup/cpu.max"), Path("/sys/fs/cgroup/cpu/cpu.cfs_quota_us"))


def cgroup_cpus() -> float | None:
    """The CPU quota of this process's cgroup in CPUs (v2 ``cpu.max`` or v1 ``cfs_quota_us``; None: none)."""
    try:
        if CGROUP_FILES[0].is_file():
            quota, period = CGROUP_FILES[0].read_text().split()[:2]
            return None if quota == "max" else int(quota) / int(period)
        if CGROUP_FILES[1].is_file():
            quota = int(CGROUP_FILES[1].read_text())
            period = int((CGROUP_FILES[1].parent / "cpu.cfs_period_us").read_text())
            return None if quota <= 0 else quota / period
    except (OSError, ValueError):
        return None
    return None


def available_cpus() -> int:
    """CPUs this process may run on: its affinity mask, capped by the cgroup quota (at least 1)."""
    n = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    quota = cgroup_cpus()
    if quota is not None:
        n = min(n, max(1, math.floor(quota)))
    return max(1, n)


def training_threads(setting) -> int:
    """``torch_threads`` of the config: ``auto`` (:func:`available_cpus`) or a positive number."""
    if setting in (None, "auto"):
        return available_cpus()
    try:
        n = int(setting)
    except (TypeError, ValueError):
        n = 0
    if n < 1:
        raise BoxMapError(f"torch_threads must be 'auto' or a positive integer, got {setting!r}")
    return n


def set_training_threads(setting) -> int:
    """Set torch's intra-op threads for training (:func:`training_threads`); returns the number."""
    n = training_threads(setting)
    torch.set_num_threads(n)
    return n
