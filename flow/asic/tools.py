"""The LSI flow's tools: Debian's qflow (Yosys, graywolf, qrouter, magic, netgen), the OSU
0.18 um cells and OpenSTA, installed when missing (as root), and their versions."""

import os
import shutil
import subprocess
from pathlib import Path

__all__ = ["FlowError", "PACKAGES", "TECH", "CELL_MODELS", "LIBERTY", "missing_packages",
           "ensure_packages", "tool_versions", "tools_present"]

#: Debian's packages of the flow (qflow depends on graywolf, qrouter, magic, netgen-lvs
#: and its own Yosys).
PACKAGES = ("qflow", "qflow-tech-osu018", "opensta")
#: The OSU 0.18 um technology as qflow-tech-osu018 installs it: liberty, LEF, SPICE and
#: the cells' Verilog models; no cell layouts (a GDS of this flow holds the cells'
#: abstracts).
TECH = Path("/usr/share/qflow/tech/osu018")
LIBERTY = TECH / "osu018_stdcells.lib"
CELL_MODELS = TECH / "osu018_stdcells.v"
_QFLOW_BIN = Path("/usr/lib/qflow/bin")


class FlowError(RuntimeError):
    """A flow that cannot go on; the message says why (and what to do)."""


def _installed(package):
    try:
        out = subprocess.run(["dpkg-query", "-W", "-f=${Status}", package],
                             capture_output=True, text=True)
    except FileNotFoundError:
        return False
    return out.returncode == 0 and out.stdout.endswith(" installed")


def missing_packages():
    """The flow's Debian packages not installed here."""
    return [p for p in PACKAGES if not _installed(p)]


def tools_present():
    """Whether the flow can run here (its packages installed and Icarus Verilog on PATH)."""
    return not missing_packages() and shutil.which("iverilog") is not None


def ensure_packages(progress=print):
    """Install the missing packages with apt-get when this process is root (one ``apt-get
    update``, then the install, saying so); otherwise raise :class:`FlowError` naming the
    packages and the command. A failed apt-get is reported with its last lines; its checks
    (signatures among them) are never bypassed."""
    missing = missing_packages()
    if not missing:
        return
    command = f"apt-get update && apt-get install -y {' '.join(missing)}"
    if os.geteuid() != 0:
        raise FlowError(f"the LSI flow needs the Debian packages {', '.join(missing)}: "
                        f"install them as root with: {command}")
    progress(f"installing {', '.join(missing)} with apt-get (as root; about a minute)")
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    for args in (["apt-get", "update"], ["apt-get", "install", "-y", *missing]):
        run = subprocess.run(args, capture_output=True, text=True, env=env)
        if run.returncode != 0:
            tail = "\n".join((run.stdout + run.stderr).strip().splitlines()[-6:])
            raise FlowError(f"{' '.join(args)} failed (exit {run.returncode}):\n{tail}")
    still = missing_packages()
    if still:
        raise FlowError(f"apt-get ran but {', '.join(still)} is still not installed")


def _version(package):
    out = subprocess.run(["dpkg-query", "-W", "-f=${Version}", package],
                         capture_output=True, text=True)
    return out.stdout.strip() if out.returncode == 0 else None


def _first_line(args):
    try:
        out = subprocess.run(args, capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return None
    lines = (out.stdout + out.stderr).strip().splitlines()
    return lines[0].strip() if lines else None


def tool_versions():
    """The versions of the flow's tools: Debian's package versions, and what Yosys, OpenSTA
    and Icarus say of themselves."""
    versions = {p: _version(p) for p in (*PACKAGES, "graywolf", "qrouter", "magic",
                                         "netgen-lvs", "iverilog")}
    versions["yosys"] = _first_line([str(_QFLOW_BIN / "yosys"), "-V"])
    versions["opensta"] = _first_line(["sta", "-version"])
    return versions
