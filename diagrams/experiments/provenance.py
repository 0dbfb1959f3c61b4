"""Which code made a result: `code_version()` is the package version plus a hash of the installed
source, `0.1.0+src.<12 hex>`, so that a finished case made by other code is never taken for a
current one.

The hash covers every file the four packages install (.py, .yaml, .csv, .urdf, .xml), in sorted
order, path and contents. It is stricter than a git commit (it sees uncommitted edits, and an
installed wheel has no .git) and looser where it should be (a commit that changes only the README
or the tests reruns nothing). `git_commit()` is recorded beside it for a reader, never compared.
"""

import functools
import hashlib
import subprocess
from importlib import metadata
from pathlib import Path
from typing import Optional

LAYERS = ("models", "systems", "analysis", "diagrams")
SOURCE_SUFFIXES = (".py", ".yaml", ".csv", ".urdf", ".xml")


def source_hash(roots) -> str:
    """sha256 (hex) over the relative paths and contents of the source files under `roots`
    (a mapping name -> folder), skipping caches."""
    h = hashlib.sha256()
    for name in sorted(roots):
        root = Path(roots[name])
        for p in sorted(root.rglob("*")):
            if p.suffix in SOURCE_SUFFIXES and "__pycache__" not in p.parts and p.is_file():
                h.update(f"{name}/{p.relative_to(root).as_posix()}\0".encode())
                h.update(p.read_bytes())
                h.update(b"\0")
    return h.hexdigest()


def _installed_roots() -> dict:
    import importlib

    return {layer: Path(importlib.import_module(f"locosoil.{layer}").__file__).parent for layer in LAYERS}


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """`<package version>+src.<first 12 hex of the source hash>` of the code running now (the
    installed source does not change within a process, so it is hashed once)."""
    try:
        version = metadata.version("locosoil")
    except metadata.PackageNotFoundError:
        version = "0+unknown"
    return f"{version}+src.{source_hash(_installed_roots())[:12]}"


@functools.lru_cache(maxsize=1)
def git_commit() -> Optional[str]:
    """The checkout's commit (with `-dirty` when it has uncommitted changes), or None without git."""
    here = Path(__file__).resolve().parent
    try:
        run = functools.partial(subprocess.run, cwd=here, capture_output=True, text=True, timeout=5)
        head = run(["git", "rev-parse", "--short=12", "HEAD"])
        if head.returncode != 0:
            return None
        dirty = run(["git", "status", "--porcelain", "--untracked-files=no"]).stdout.strip()
        return head.stdout.strip() + ("-dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return None


def Provenance() -> dict:
    """The fields every outcome JSON carries: `code_version` (compared on resume) and `git_commit`."""
    return {"code_version": code_version(), "git_commit": git_commit()}
