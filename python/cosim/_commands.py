"""The package's two commands, `cosim` (the command line) and `cosim-host`
(the isolation host), and where they are installed: both run the master's own
code in `cosim._native`, so a sweep started from Python runs its points with
the same `cosim run`, and an isolated unit's host speaks the same protocol as
the master that started it. Must never start a simulation itself."""

from __future__ import annotations

import os
import shutil
import sys
import sysconfig
from typing import Optional


def _installed(name: str) -> Optional[str]:
    """The package's command `name`: in the scripts folder of this interpreter
    (a venv's bin/), beside the interpreter, or on PATH; None when not found."""
    folders = [sysconfig.get_path("scripts"), os.path.dirname(sys.executable)]
    for d in folders:
        p = os.path.join(d, name) if d else ""
        if p and os.path.isfile(p) and os.access(p, os.X_OK):
            return p
    return shutil.which(name)


def host_command() -> Optional[str]:
    """The isolation host a run starts for an isolated unit: `$COSIM_HOST`
    when set, else the package's `cosim-host` (None: the master's own lookup,
    which then names what it looked for)."""
    return os.environ.get("COSIM_HOST") or _installed("cosim-host")


def cosim_command() -> str:
    """The `cosim` command a sweep starts for each point."""
    p = _installed("cosim")
    if p is None:
        raise FileNotFoundError("the package's `cosim` command is not installed (pip install ./python puts it beside the interpreter)")
    return p


def cli() -> None:
    """`cosim ...`: the command line, in this process."""
    from . import _native

    exe = os.path.abspath(sys.argv[0]) if os.path.isfile(sys.argv[0]) else cosim_command()
    sys.exit(_native.cli(["cosim", *sys.argv[1:]], exe, host_command()))


def host() -> None:
    """`cosim-host --parent PID`: hosts one isolated unit for the master PID."""
    from . import _native

    sys.exit(_native.host_main(sys.argv[1:]))
