"""Episode records streamed to a JSONL file as they finish, and a stopped run resumed from it.

``affsim eval-policy`` writes ``NAME.jsonl`` beside its summary ``NAME.json``:

* line 1: ``{"header": {...}}``, what makes the records (env, policy, predictor,
  split, seed, env kwargs; not the number of episodes or workers, which
  change no record);
* then each finished episode's record (a dict with ``"episode"``), in
  episode order;
* after each episode (a batch with several workers), a checkpoint:
  ``{"policy_rng": STATE, "episodes_done": N}``.  ``affsim eval-policy``
  plans every episode with its own generator, so its STATE is null: a
  resumed run needs none to draw what an uninterrupted one would.

Every line is written whole and flushed (then fsynced at each checkpoint), so a
killed run loses at most the episode in flight.  :meth:`EpisodeLog.open` with
``resume=True`` keeps the records up to the last checkpoint (dropping a torn
last line), refuses a log made by a different configuration, and appends from
there.  Records: ``[json.loads(l) for l in open(path)]`` and keep the dicts
with ``"episode"``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

FORMAT = "affsim-eval-records-v1"


def read_log(path: str | Path) -> tuple[dict[str, Any], list[dict[str, Any]], Any, int]:
    """The header, the records up to the last checkpoint, its rng state and its byte offset.

    Raises:
        ValueError: the file is not an eval-policy records log.
    """
    path = Path(path)
    header: dict[str, Any] | None = None
    records: list[dict[str, Any]] = []
    pending: list[dict[str, Any]] = []
    state, good, offset = None, 0, 0
    with open(path, "rb") as f:
        for raw in f:
            offset += len(raw)
            if not raw.endswith(b"\n"):
                break  # torn by a kill: never a whole line
            try:
                line = json.loads(raw)
            except json.JSONDecodeError:
                break
            if header is None:
                if not isinstance(line, dict) or line.get("header", {}).get("format") != FORMAT:
                    raise ValueError(f"{path} is not an affsim eval-policy records log ({FORMAT})")
                header, good = line["header"], offset
            elif "policy_rng" in line:
                records += pending
                pending = []
                if line.get("episodes_done") != len(records):
                    raise ValueError(
                        f"{path}: a checkpoint says {line.get('episodes_done')} episodes done "
                        f"after {len(records)} records"
                    )
                state, good = line["policy_rng"], offset
            else:
                if line.get("episode") != len(records) + len(pending):
                    raise ValueError(
                        f"{path}: record of episode {line.get('episode')} where episode "
                        f"{len(records) + len(pending)} was due"
                    )
                pending.append(line)
    if header is None:
        raise ValueError(f"{path} is empty: not an affsim eval-policy records log")
    return header, records, state, good


class EpisodeLog:
    """An open records log; :meth:`write` appends finished episodes."""

    def __init__(self, path: Path, file) -> None:
        self.path = path
        self._file = file

    @classmethod
    def open(
        cls, path: str | Path, header: dict[str, Any], resume: bool
    ) -> tuple[EpisodeLog, list[dict[str, Any]], Any]:
        """Start a log (or continue one): the log, the records kept and the rng state to restore.

        Args:
            path: the JSONL file.
            header: what makes the records (JSON values); a resumed log's must equal it.
            resume: continue the log at ``path`` if there is one; otherwise
                start afresh, replacing it.

        Raises:
            ValueError: resuming a log whose header differs (the differing keys are named).
        """
        path = Path(path)
        header = {"format": FORMAT, **header}
        if resume and path.exists():
            old, records, state, good = read_log(path)
            # through JSON, so that tuples and lists compare equal
            new = json.loads(json.dumps(header))
            diff = sorted(k for k in old.keys() | new.keys() if old.get(k) != new.get(k))
            if diff:
                details = "; ".join(f"{k}: {old.get(k)!r} there, {new.get(k)!r} now" for k in diff)
                raise ValueError(
                    f"--resume: {path} was made by a different configuration ({details}); "
                    "give the same arguments, or another --out"
                )
            f = open(path, "r+b")  # kept open across the run: close()
            f.truncate(good)  # drop a torn line or a batch without its checkpoint
            f.seek(good)
            return cls(path, f), records, state
        path.parent.mkdir(parents=True, exist_ok=True)
        f = open(path, "wb")
        log = cls(path, f)
        log._line({"header": header})
        log._sync()
        return log, [], None

    def _line(self, obj: Any) -> None:
        self._file.write(json.dumps(obj).encode() + b"\n")
        self._file.flush()

    def _sync(self) -> None:
        os.fsync(self._file.fileno())

    def write(self, records: list[dict[str, Any]], done: int, rng_state: Any) -> None:
        """Append finished records and the checkpoint after them (``done`` episodes in all)."""
        for r in records:
            self._line(r)
        self._line({"policy_rng": rng_state, "episodes_done": done})
        self._sync()

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> EpisodeLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
