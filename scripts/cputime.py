"""Run a command and print the CPU time it and its processes spent (for ``make test``).

Run: ``python scripts/cputime.py LABEL COMMAND [ARG ...]``. Exits with the command's status;
prints ``LABEL CPU: 201.3 s (user+sys, children included), 118.0 s wall`` at the end. Child processes count once they have been waited for (pytest's workers, the commands
the tests start), as ``/usr/bin/time`` counts them; nothing else is needed.
"""

from __future__ import annotations

import resource
import subprocess
import sys
import time


def main(argv: list[str]) -> int:
    if len(argv) < 2:
        print("usage: cputime.py LABEL COMMAND [ARG ...]", file=sys.stderr)
        return 2
    label, command = argv[0], argv[1:]
    start = time.monotonic()
    code = subprocess.call(command)
    wall = time.monotonic() - start
    used = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = used.ru_utime + used.ru_stime
    print(f"{label} CPU: {cpu:.1f} s (user+sys, children included), {wall:.1f} s wall")
    return code


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
