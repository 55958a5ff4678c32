"""Checks of every output and sink before any simulation starts: out directory, .rrd file,
rerun viewer URL. Each raises ``ValueError`` naming the flag and its value (exit code 2), or
``ConnectionError`` when a viewer does not answer (exit code 6), so a long run never fails
at its very end on a path or a URL.
"""

from __future__ import annotations

import os
import socket
from pathlib import Path
from urllib.parse import urlsplit

__all__ = ["CONNECT_SCHEMES", "check_out_dir", "check_rrd_path", "check_connect_url"]

CONNECT_SCHEMES = ("rerun", "rerun+http", "rerun+https")
_PROBE_TIMEOUT_S = 2.0


def _non_empty(flag: str, value) -> str:
    if not isinstance(value, (str, os.PathLike)) or not str(value).strip():
        raise ValueError(f"{flag} {value!r}: give a non-empty path")
    return str(value)


def check_out_dir(path, flag: str = "--out") -> Path:
    """The output directory, created if missing; ValueError if empty, not a directory or not writable."""
    out = Path(_non_empty(flag, path))
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ValueError(f"{flag} {str(path)!r}: cannot create the directory ({err.strerror})") from None
    if not out.is_dir() or not os.access(out, os.W_OK | os.X_OK):
        raise ValueError(f"{flag} {str(path)!r} is not a writable directory")
    return out


def check_rrd_path(path, flag: str = "--rrd") -> Path:
    """A writable .rrd file path: not empty, not a directory, in an existing writable directory."""
    rrd = Path(_non_empty(flag, path))
    if rrd.is_dir():
        raise ValueError(f"{flag} {str(path)!r} is a directory; give a file path")
    parent = rrd.parent
    if not parent.is_dir():
        raise ValueError(f"{flag} {str(path)!r}: directory {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK) or (rrd.exists() and not os.access(rrd, os.W_OK)):
        raise ValueError(f"{flag} {str(path)!r}: not writable here")
    return rrd


def check_connect_url(url, *, probe: bool = True, flag: str = "--connect") -> str:
    """A rerun gRPC URL ``rerun+http://HOST:PORT/proxy``; with ``probe`` a viewer must accept a
    TCP connection there within 2 s (ConnectionError otherwise)."""
    if not isinstance(url, str) or not url.strip():
        raise ValueError(f"{flag} {url!r}: give a URL such as rerun+http://127.0.0.1:9876/proxy")
    parts = urlsplit(url)
    if parts.scheme not in CONNECT_SCHEMES:
        raise ValueError(f"{flag} {url!r}: the scheme must be one of {', '.join(s + '://' for s in CONNECT_SCHEMES)}")
    try:
        host, port = parts.hostname, parts.port
    except ValueError:
        host, port = None, None
    if not host or port is None:
        raise ValueError(f"{flag} {url!r}: give HOST:PORT, e.g. rerun+http://127.0.0.1:9876/proxy")
    if probe:
        try:
            socket.create_connection((host, port), timeout=_PROBE_TIMEOUT_S).close()
        except OSError as err:
            raise ConnectionError(f"{flag} {url!r}: no rerun viewer answers at {host}:{port} "
                                  f"({err.strerror or err}); start one with `rerun` or use --rrd") from None
    return url
