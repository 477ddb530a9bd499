"""Find ns-3 and build the replay program against it.

ns-3 comes from the PyPI wheel ``ns3`` (``pip install 'swarmscout[ns3]'``), which carries
ns-3's shared libraries and headers. The replay is a small C++ program (``replay.cc`` beside
this file) compiled once against them with the system's C++ compiler (``$CXX``, a command with
flags if need be; default g++) and cached under ``$SWARMSCOUT_CACHE`` (default
``~/.cache/swarmscout``), keyed by the source, the ns-3 build and ``$CXX``; every run is then one process of it. (The wheel's own Python bindings compile ns-3's
headers with cppyy at every import, about 10 s per process, which parallel replays would pay
again and again.)
"""

from __future__ import annotations

import fcntl
import hashlib
import os
import pwd
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

from ..errors import SwarmscoutError, environment_error

__all__ = ["Ns3", "find_ns3", "replay_binary"]

SOURCE = Path(__file__).with_name("replay.cc")
MODULES = ("core", "network", "internet", "mobility", "wifi", "propagation", "olsr", "aodv", "dsdv", "flow-monitor")
INSTALL_HINT = "install it with `pip install 'swarmscout[ns3]'` (the PyPI wheel `ns3`, 3.44)"


@dataclass(frozen=True)
class Ns3:
    """An ns-3 installation: its version and where its headers and libraries are."""

    version: str
    include: Path
    lib: Path


def find_ns3() -> Ns3:
    """The ns-3 of the installed ``ns3`` wheel, or a [`SwarmscoutError`][swarmscout.errors.SwarmscoutError] saying how to get it."""
    try:
        dist = metadata.distribution("ns3")
    except metadata.PackageNotFoundError:
        raise SwarmscoutError("ns-3 is not installed", INSTALL_HINT) from None
    root = Path(str(dist.locate_file("ns3")))
    include, lib = root / "include", root / "lib64"
    if not (include / "ns3" / "core-module.h").is_file() or not lib.is_dir():
        raise SwarmscoutError(f"the installed ns3 package ({root}) has no ns-3 headers and libraries", INSTALL_HINT)
    version = dist.version
    libs = sorted(lib.glob("libns3.*-core*.so"))
    if libs:  # libns3.44-core.so: the ns-3 release the libraries are
        version = libs[0].name.split("-")[0].removeprefix("libns")
    return Ns3(version=version, include=include, lib=lib)


def _cache_dir() -> Path:
    """``$SWARMSCOUT_CACHE``, else ``~/.cache/swarmscout``; ``~`` is ``$HOME`` if it is an absolute
    path, else the user's home in the password database (an empty or relative ``HOME`` would
    put the cache in ``/`` or the working folder)."""
    explicit = os.environ.get("SWARMSCOUT_CACHE", "").strip()
    if explicit:
        return Path(explicit).absolute()
    home = os.environ.get("HOME", "")
    if not os.path.isabs(home):
        try:
            home = pwd.getpwuid(os.getuid()).pw_dir
        except KeyError:
            home = ""
    if not os.path.isabs(home):
        raise SwarmscoutError("no folder for the ns-3 replay's build cache: HOME is not an absolute path "
                              f"(`{os.environ.get('HOME', '')[:80]}`) and the user has no home",
                              "set SWARMSCOUT_CACHE=FOLDER (or HOME)")
    return Path(home) / ".cache" / "swarmscout"


def _compiler() -> list[str]:
    """The C++ compiler command: ``$CXX`` split as a shell would (a compiler with flags, say
    ``g++ -O1`` or ``ccache g++``), else g++ or c++ from the PATH."""
    raw = os.environ.get("CXX", "").strip()
    if not raw:
        cxx = shutil.which("g++") or shutil.which("c++")
        if not cxx:
            raise SwarmscoutError("no C++ compiler found to build the ns-3 replay", "install g++ (apt-get install g++) or set CXX")
        return [cxx]
    try:
        cmd = shlex.split(raw)
    except ValueError as err:
        raise SwarmscoutError(f"CXX: `{raw[:200]}` is not a command ({err})",
                              "set CXX to a compiler and its flags, e.g. CXX=g++ or CXX=\"g++ -O1\"") from None
    if shutil.which(cmd[0]) is None:
        raise SwarmscoutError(f"CXX: the compiler `{cmd[0][:200]}` (of CXX=`{raw[:200]}`) is not found",
                              "install it, or set CXX to a compiler on the PATH, e.g. CXX=g++")
    return cmd


def replay_binary(ns3: Ns3 | None = None, netanim: bool = False) -> Path:
    """The replay program for ``ns3`` (the installed one by default), compiled if needed;
    ``netanim``: the build that can write NetAnim's animation (``--netanim``), kept apart because
    NetAnim's module (it links LTE, WiMAX, UAN, ...) slows every start of the program."""
    ns3 = ns3 or find_ns3()
    src = SOURCE.read_bytes()
    flavour = "-netanim" if netanim else ""
    # a compiler set in CXX (with its flags) makes its own build; the default one keeps its key
    chosen = os.environ.get("CXX", "").strip()
    blob = src + str(ns3.include).encode() + ns3.version.encode() + flavour.encode()
    key = hashlib.sha256(blob + (b"\0" + chosen.encode() if chosen else b"")).hexdigest()[:16]
    cache = _cache_dir()
    exe = cache / f"swarmscout-replay{flavour}-ns{ns3.version}-{key}"
    if exe.is_file():
        return exe
    cxx = _compiler()
    try:
        cache.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise environment_error(err, f"cannot create the build cache `{cache}`", path=cache) from None
    with open(cache / ".lock", "w") as lock:  # parallel callers compile once
        fcntl.flock(lock, fcntl.LOCK_EX)
        if exe.is_file():
            return exe
        tmp = exe.with_name(exe.name + f".{os.getpid()}.tmp")
        libs = [f"-lns{ns3.version}-{m}" for m in MODULES]
        extra: list[str] = []
        if netanim:
            # the wheel's config-store (which LTE needs) refers to GTK without linking it; the
            # replay never calls it, so its symbols may stay unresolved
            extra = ["-DSWARMSCOUT_NETANIM", "-Wl,--allow-shlib-undefined"]
            libs.append(f"-lns{ns3.version}-netanim")
        cmd = [*cxx, "-std=c++20", "-O2", "-ffp-contract=off", *extra, "-o", str(tmp), str(SOURCE), f"-I{ns3.include}",
               f"-L{ns3.lib}", f"-Wl,-rpath,{ns3.lib}", *libs]
        print(f"building the ns-3 replay program (once): {shlex.join(cmd[:len(cxx) + 1])} ...", file=sys.stderr)
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True)
        except OSError as err:
            raise SwarmscoutError(f"CXX: cannot run the compiler `{cxx[0]}`: {err.strerror or err}",
                                  "set CXX to a C++ compiler you may run, e.g. CXX=g++") from None
        if proc.returncode != 0:
            tmp.unlink(missing_ok=True)
            raise SwarmscoutError(f"compiling the ns-3 replay failed:\n{proc.stderr[-2000:]}",
                                  "check the C++ compiler (C++20) and the ns3 wheel")
        os.replace(tmp, exe)
    return exe
