import os
import signal
import sys

import pytest

# Tests share 2 cores with whatever else runs: one intra-op thread keeps timings predictable.
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MUJOCO_GL", "egl")
# A suite started in the background (`cmd &` in a script) inherits SIGINT ignored, and so would
# every process the tests start: the Ctrl-C tests need it back to Python's default.
signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture(autouse=True)
def _torch_threads():
    if "torch" in sys.modules:  # never import torch just for this: it costs seconds
        sys.modules["torch"].set_num_threads(1)
    yield
