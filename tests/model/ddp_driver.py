"""``run_train`` of a JSON TrainConfig, for ``torchrun`` in tests/model/test_train_ddp.py.

``torchrun --standalone --nproc-per-node N -m tests.model.ddp_driver CONFIG_JSON [STOP_AFTER]``:
the CLI has no ``stop_after`` (a run interrupted on purpose), which the resume test needs.
"""

from __future__ import annotations

import json
import sys

from affsim.model.train import run_train
from affsim.model.train_config import TrainConfig


def main(argv: list[str]) -> None:
    stop_after = int(argv[1]) if len(argv) > 1 else None
    result = run_train(TrainConfig(**json.loads(argv[0])), progress=False, stop_after=stop_after)
    print(f"trained to step {result.step}")


if __name__ == "__main__":
    main(sys.argv[1:])
