"""Numba-compiled kernels: plain arrays and scalars in, plain arrays out.

Nothing in this package knows about dataclasses, xarray or files; the orchestration layers
(``geardyn.stroboscopic``, ``geardyn.shooting``, continuation, diagrams, basins) call these.

Numba's on-disk cache (``cache=True``) checks only the source file of each cached function,
not the files of the functions it calls and inlines: after an upgrade that changed a callee,
a caller could load stale machine code.  On import we therefore compare a digest of all kernel
sources with the one stored beside the cache and drop the cached kernels when they differ.
"""

import hashlib
from pathlib import Path

#: numba options of the kernels that run once per grid step or per period and take the model's
#: tables and a trajectory's scratch arrays: compiled without numba's reference-counting runtime
#: (``_nrt=False``).  They allocate nothing and return no arrays, and numba's refcount pruning
#: cannot remove the atomic increments and decrements of the arrays they unpack from tuples or
#: view (numba/numba#2350): those were a third of the generic flow's run time and a fifth of the
#: seed map's.  Arithmetic is unchanged (results bitwise the same).
STEP_KERNEL = {"cache": True, "_nrt": False}


def _drop_stale_numba_cache(here: Path = Path(__file__).parent, extra=()) -> None:
    """Delete numba's cached kernels under ``here/__pycache__`` unless the stored digest of the
    sources in ``here`` (and in the folders ``extra`` whose functions they inline) matches."""
    digest = hashlib.sha256()
    for src in [f for folder in (here, *extra) for f in sorted(folder.glob("*.py"))]:
        digest.update(src.name.encode())
        digest.update(src.read_bytes())
    cache = here / "__pycache__"
    stamp = cache / "geardyn-kernels.sha256"
    try:
        if stamp.is_file() and stamp.read_text() == digest.hexdigest():
            return
        cache.mkdir(exist_ok=True)
        for f in list(cache.glob("*.nbi")) + list(cache.glob("*.nbc")):
            f.unlink(missing_ok=True)
        stamp.write_text(digest.hexdigest())
    except OSError:  # read-only installation: numba then caches elsewhere or not at all
        pass


_drop_stale_numba_cache()
