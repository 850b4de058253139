import os
import sys

import pytest

# Tests share 2 cores with whatever else runs: one intra-op thread keeps timings predictable.
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture(autouse=True)
def _torch_threads():
    if "torch" in sys.modules:  # never import torch just for this: it costs seconds
        sys.modules["torch"].set_num_threads(1)
    yield
