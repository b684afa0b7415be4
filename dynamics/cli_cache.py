"""``rodsleeve cache info | clear``: numba's cache of compiled kernels (:mod:`dynamics._numba_cache`).

Imports nothing heavy.
"""

from __future__ import annotations

import json
import shutil

__all__ = ["add_cache_parser"]


def _folder_size(folder) -> int:
    return sum(f.stat().st_size for f in folder.rglob("*") if f.is_file())


def _run_info(args) -> int:
    import os

    from . import _numba_cache as nc

    root = nc.cache_root()
    current = nc.cache_dir()
    active = os.environ.get("NUMBA_CACHE_DIR", "")
    keys = sorted(p.name for p in root.iterdir() if p.is_dir()) if root.is_dir() else []
    info = {
        "cache_root": str(root),
        "key": current.name,
        "folder": str(current),
        "numba_cache_dir": active,
        "keyed": active == str(current),
        "kernels_cached": nc.cached_kernels(current),
        "bytes": _folder_size(current) if current.is_dir() else 0,
        "kernel_sources": [str(f) for f in nc.kernel_sources()],
        "other_keys": [k for k in keys if k != current.name],
    }
    if args.json:
        print(json.dumps(info, indent=1))
        return 0
    print(f"numba cache folder: {info['folder']}")
    print(f"  key {info['key']} (SHA-256 of {len(info['kernel_sources'])} kernel files), "
          f"{info['kernels_cached']} kernels cached, {info['bytes'] / 1e6:.1f} MB")
    if not info["keyed"]:
        print(f"  not in use: NUMBA_CACHE_DIR = {active!r} (set by you) or "
              "RODSLEEVE_NUMBA_CACHE=0")
    if info["other_keys"]:
        print(f"  {len(info['other_keys'])} folder(s) of other sources under {root} "
              "(`rodsleeve cache clear` removes them)")
    return 0


def _run_clear(args) -> int:
    from . import _numba_cache as nc

    root = nc.cache_root()
    removed = 0
    existed = root.is_dir()
    if existed:
        removed = _folder_size(root)
        shutil.rmtree(root)
    if args.json:
        print(json.dumps({"removed": str(root) if existed else None, "bytes": removed}))
    elif existed:
        print(f"removed {root} ({removed / 1e6:.1f} MB); the next run compiles the kernels")
    else:
        print(f"nothing to remove: {root} does not exist")
    return 0


def add_cache_parser(subparsers) -> None:
    """Register ``cache info`` and ``cache clear``."""
    p = subparsers.add_parser(
        "cache", help="show or clear numba's cache of compiled kernels",
        description="numba's compiled kernels are cached in a per-user folder keyed by a "
        "hash of the kernel sources, so an edit never runs stale code; `info` shows the "
        "folder, `clear` removes every cached kernel (of every source version).")
    sub = p.add_subparsers(dest="cache_command", metavar="ACTION", required=True)
    for name, func, text in (("info", _run_info, "show the cache folder, its key and size"),
                             ("clear", _run_clear, "remove every cached kernel")):
        q = sub.add_parser(name, help=text, description=text)
        q.add_argument("--json", action="store_true", help="print one JSON object")
        q.set_defaults(func=func)
