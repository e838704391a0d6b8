"""Servers started by a command: the address it prints, and who listens where."""

from __future__ import annotations

import re
import subprocess
from collections.abc import Sequence
from pathlib import Path


def listening(port: int) -> set[str]:
    """Local IPv4 addresses listening on ``port`` (from /proc/net/tcp)."""
    found = set()
    for line in Path("/proc/net/tcp").read_text().splitlines()[1:]:
        local, state = line.split()[1], line.split()[3]
        addr, p = local.split(":")
        if int(p, 16) == port and state == "0A":
            found.add(".".join(str(b) for b in reversed(bytes.fromhex(addr))))
    return found


def start(cmd: Sequence[str], pattern: str, cwd: Path) -> tuple[subprocess.Popen[str], str]:
    """Start ``cmd`` and read its stderr up to the first line matching ``pattern``; the
    process and the pattern's first group (the address the server printed)."""
    proc = subprocess.Popen(list(cmd), stderr=subprocess.PIPE, text=True, cwd=cwd)
    assert proc.stderr is not None
    for line in proc.stderr:
        m = re.search(pattern, line)
        if m:
            return proc, m.group(1)
    proc.kill()
    raise AssertionError(f"{cmd[1]}: the server's address was not printed")
