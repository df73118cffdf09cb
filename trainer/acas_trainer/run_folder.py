"""The run folder of a resumable job (acas-train, acas-distill, acas-solve-table): its config
dump, its atomic checkpoint and its CSV log, one implementation for the three.

A kill at any moment leaves either the previous checkpoint or the new one, never a torn
file (written beside it, then renamed). A resumed run's log drops the rows written after
the checkpoint it restarts from, so the log never repeats or skips a step.
"""
from __future__ import annotations

import csv
import os
from pathlib import Path
from typing import Callable

from .config import dump_yaml

CHECKPOINT_NAMES = ("checkpoint.pt", "checkpoint.npz")
"""What a run folder's checkpoint is called (torch for the learners, numpy for the solver)."""


class RunFolder:
    def __init__(self, path: Path, config, checkpoint_name: str = "checkpoint.pt"):
        self.path = Path(path)
        self.path.mkdir(parents=True, exist_ok=True)
        self.checkpoint_path = self.path / checkpoint_name
        dump_yaml(config, self.path / "config.yaml")

    def write_atomically(self, path: Path, write: Callable[[Path], None]) -> None:
        """write(tmp) then rename tmp over path: readers see the old file or the new one."""
        tmp = path.with_name(f"{path.stem}.tmp{path.suffix}")
        write(tmp)
        os.replace(tmp, path)

    def save_checkpoint(self, write: Callable[[Path], None]) -> None:
        self.write_atomically(self.checkpoint_path, write)

    def log(self, name: str, columns: list[str], resume_after: int | None = None) -> "CsvLog":
        """The run's CSV log `name`; resume_after (the checkpoint's step) keeps the rows up to
        that step and appends after them, None starts it afresh."""
        return CsvLog(self.path / name, columns, resume_after)


class CsvLog:
    """A CSV log whose first column is the step; flushed after every row."""

    def __init__(self, path: Path, columns: list[str], resume_after: int | None = None):
        self.path, self.columns = path, list(columns)
        rows = []
        if resume_after is not None and path.exists():
            with open(path, newline="") as fh:
                rows = [r for r in csv.DictReader(fh) if r.get(self.columns[0]) and
                        int(float(r[self.columns[0]])) <= resume_after]
        self._file = open(path, "w", newline="")
        self._writer = csv.DictWriter(self._file, fieldnames=self.columns, extrasaction="ignore")
        self._writer.writeheader()
        self._writer.writerows(rows)
        self._file.flush()

    def write(self, row: dict) -> None:
        self._writer.writerow(row)
        self._file.flush()

    def close(self) -> None:
        self._file.close()
