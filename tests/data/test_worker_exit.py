"""A training process exits even when a DataLoader iterator was never shut down: its workers ignore SIGTERM
(boxmap.training.interrupts), so multiprocessing's own exit hook would wait for them for ever."""

import subprocess
import sys

PROBE = """
from torch.utils.data import DataLoader, IterableDataset
from boxmap.data import datamodule

class Forever(IterableDataset):
    def __iter__(self):
        while True:
            yield 1

init = datamodule._leave_signals_to_trainer
loader = DataLoader(Forever(), batch_size=1, num_workers=1, worker_init_fn=init)
it = iter(loader)
next(it)
KEEP = [it]  # still referenced at exit, as the fit loop's iterator can be
print("done", flush=True)
"""


def test_process_exits_with_a_live_worker_iterator():
    res = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and res.stdout.strip() == "done"
    assert "Traceback" not in res.stderr
