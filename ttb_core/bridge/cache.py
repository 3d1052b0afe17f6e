"""A reduced bridge kept on disk, so that every process of a machine uses the same bits.

The Craig-Bampton reduction of the paper bridge takes about 2 s and its eigen solutions are not bit-reproducible
across processes (multithreaded LAPACK sums in a varying order: differences of about 3e-10). A per-node run
(the track-bridge node in its own process) and a monolithic run would then not be bit-identical. Here the first
process that needs a reduction computes it and publishes it as ``<name>-<key>.npz`` (written to a private
temporary file, then hard-linked into place, so a concurrent process either finds the complete file or links
its own first); every process, the first included, then loads that file. The key hashes the arguments, the
source of ``ttb_core/bridge`` and the numpy / scipy versions, so a code change makes a new file.

Directory: ``$TTB_CACHE_DIR`` (empty or ``off``: no disk cache, every process reduces for itself), else
``$XDG_CACHE_HOME/ttb``, else ``~/.cache/ttb``. A file that cannot be read is reduced again and replaced.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Callable

import numpy as np
import scipy

from .craig_bampton import ReducedModel


def cache_dir() -> Path | None:
    """The reduction cache directory, or None when disabled (``TTB_CACHE_DIR`` empty or 'off')."""
    env = os.environ.get("TTB_CACHE_DIR")
    if env is not None:
        return None if env.strip() in ("", "off") else Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "ttb"


def cache_key(*parts) -> str:
    """16 hex digits of sha256 over the parts, the ttb_core/bridge sources and the numpy / scipy versions."""
    h = hashlib.sha256(repr(parts).encode())
    for src in sorted(Path(__file__).parent.glob("*.py")):
        h.update(src.name.encode())
        h.update(src.read_bytes())
    h.update(f"numpy {np.__version__} scipy {scipy.__version__}".encode())
    return h.hexdigest()[:16]


def cached_reduction(name: str, key: str, compute: Callable[[], ReducedModel]) -> ReducedModel:
    """The ReducedModel of ``name``/``key`` from the cache, computed and published first if missing."""
    d = cache_dir()
    if d is None:
        return compute()
    final = d / f"{name}-{key}.npz"
    if final.is_file():
        try:
            return ReducedModel.load(final)
        except Exception:                        # damaged (e.g. a disk filled up): reduce again, replace it
            final.unlink(missing_ok=True)
    red = compute()
    tmp = d / f".{name}-{key}-{os.getpid()}.npz"
    try:
        d.mkdir(parents=True, exist_ok=True)
        red.save(tmp, overwrite=True)
        try:
            os.link(tmp, final)                  # atomic publish; loses to a file another process linked first
        except FileExistsError:
            pass
    except OSError:                              # no writable cache: this process's own reduction
        return red
    finally:
        tmp.unlink(missing_ok=True)
    return ReducedModel.load(final)
