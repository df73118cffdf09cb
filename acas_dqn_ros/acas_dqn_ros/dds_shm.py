"""The Fast DDS shared-memory files a node process owns, so it can remove them when it ends.

Fast DDS's shared-memory transport gives every participant a segment of its own
(`/dev/shm/fastrtps_<random>`, about 550 KB, with its `_el` lock file) and a port file per
port it listens on (`fastrtps_port<N>`, its `_el` and `sem.fastrtps_port<N>_mutex`). They go
only when the participant is deleted, and a node process here never deletes its participant
(Fast DDS 2.14 can deadlock there: see `common.run_node`), so without this every node run
would leave about 650 KB behind and a supervisor restarting a node all day would fill
/dev/shm. Fast DDS marks what a participant owns by holding an exclusive flock on the file's
`_el` companion for the participant's lifetime (that is how its own `fastdds shm clean` tells
a live segment from a zombie); /proc/locks names the holder, so a process finds exactly its
own files, never a peer's. Removing them at exit is safe for the peers: a file that another
process has mapped stays valid for it until it unmaps it, and a peer that later opens one
of our ports to send finds none and drops the sample, as it would for any departed reader.
"""
from __future__ import annotations

import os
from pathlib import Path

SHM_DIR = Path("/dev/shm")
PREFIX = "fastrtps_"


def _exclusive_flocks(pid: int) -> set[tuple[int, int, int]]:
    """(major, minor, inode) of every file pid holds an exclusive flock on."""
    try:
        lines = Path("/proc/locks").read_text().splitlines()
    except OSError:
        return set()
    held = set()
    for line in lines:
        parts = line.split()
        if len(parts) < 6 or parts[1] != "FLOCK" or parts[3] != "WRITE" or parts[4] != str(pid):
            continue  # "->" lines are waiters, not holders
        try:
            major, minor, inode = parts[5].split(":")
            held.add((int(major, 16), int(minor, 16), int(inode)))
        except ValueError:
            continue
    return held


def owned_files(pid: int | None = None, shm_dir: Path = SHM_DIR) -> list[Path]:
    """Every Fast DDS shared-memory file process pid (default: this one) owns: the segments
    and ports whose `_el` lock it holds, with their lock files and port semaphores."""
    held = _exclusive_flocks(os.getpid() if pid is None else pid)
    if not held:
        return []
    out: list[Path] = []
    try:
        locks = [p for p in shm_dir.iterdir() if p.name.startswith(PREFIX) and p.name.endswith("_el")]
    except OSError:
        return []
    for lock in sorted(locks):
        try:
            st = lock.stat()
        except OSError:
            continue
        if (os.major(st.st_dev), os.minor(st.st_dev), st.st_ino) in held:
            base = lock.name[:-len("_el")]
            out += [shm_dir / base, lock]
            if base.startswith(PREFIX + "port"):
                out.append(shm_dir / f"sem.{base}_mutex")
    return out


def remove(paths) -> int:
    """Unlink paths that exist; how many were removed. Never raises."""
    removed = 0
    for path in paths:
        try:
            os.unlink(path)
            removed += 1
        except OSError:
            pass
    return removed
