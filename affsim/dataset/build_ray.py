"""``affsim dataset build --backend ray``: shards built as Ray tasks, written by this process.

Each shard still to build is one Ray task that returns the shard's npz bytes
(:func:`affsim.dataset.shard.encode_shard`); this process writes each one
atomically as soon as it arrives, so the output folder only needs to exist
here (a cluster's nodes need affsim installed, not the dataset's disk), an
interrupted build leaves every finished shard for the resume, and a worker
that dies has its task retried by Ray.  A shard is a pure function of the
settings and its spec, so a Ray build is byte-identical to a local one
(tested), whatever the number of workers or the order the shards finish.
"""

from __future__ import annotations

from collections.abc import Iterator

from affsim.dataset.build import BuildConfig, ShardSpec, shard_arrays
from affsim.dataset.shard import encode_shard
from affsim.ray_backend import TASK_RETRIES, ray_session

__all__ = ["build_on_ray", "encoded_shard"]


def encoded_shard(cfg: BuildConfig, spec: ShardSpec) -> bytes:
    """The npz bytes of one shard (what a Ray task runs)."""
    return encode_shard(shard_arrays(cfg, spec))


def build_on_ray(cfg: BuildConfig, todo: list[ShardSpec]) -> Iterator[tuple[ShardSpec, bytes]]:
    """Yield ``(spec, npz bytes)`` for every shard of ``todo``, in the order they finish."""
    with ray_session(cfg.workers, cfg.address) as ray:
        task = ray.remote(num_cpus=1, max_retries=TASK_RETRIES)(encoded_shard)
        cfg_ref = ray.put(cfg)
        pending = {task.remote(cfg_ref, spec): spec for spec in todo}
        while pending:
            (ref,), _ = ray.wait(list(pending), num_returns=1)
            yield pending.pop(ref), ray.get(ref)
