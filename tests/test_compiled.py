"""`spice.compiled.warm` runs every compiled kernel, so setting up leaves none to compile."""

from __future__ import annotations

import json
import subprocess
import sys

# In a fresh process: in this one other tests may have run the kernels already.
_CHECK = """
import json
from spice.compiled import warm
from spice.traffic.fpsp import kernel, stamp_kernel
from spice.traffic.queues import kernel as queues, lab_kernel
from spice.traffic.stap import rolling_kernel
warm()
kernels = {
    f"{m.__name__}.{name}": getattr(m, name)
    for m in (kernel, stamp_kernel, queues, lab_kernel, rolling_kernel)
    for name in m.__all__
}
print(json.dumps({name: len(k.signatures) for name, k in kernels.items()}))
"""


def test_warm_runs_every_kernel_of_every_kernel_module() -> None:
    done = subprocess.run(
        [sys.executable, "-c", _CHECK], capture_output=True, text=True, check=True
    )
    signatures = json.loads(done.stdout.strip().splitlines()[-1])
    assert len(signatures) == 13  # the helpers they call are compiled into them
    idle = sorted(name for name, count in signatures.items() if not count)
    assert not idle, f"kernels warm() does not run: {idle}"
