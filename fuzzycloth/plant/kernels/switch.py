"""Which kernels run, and on how many threads.

* ``FUZZYCLOTH_KERNELS=numba`` (or unset, or ``auto``): the compiled kernels, when numba imports;
  otherwise the numpy reference, with a one-time note on stderr;
* ``FUZZYCLOTH_KERNELS=numpy``: always the numpy reference;
* :func:`use` (a context manager) overrides both, for tests and benchmarks;
* ``FUZZYCLOTH_THREADS=n`` (or :func:`set_threads`): threads of the parallel kernels, used for
  models of at least PARALLEL_MIN_SPRINGS springs (:func:`_parallel`). Default 1 (the serial
  kernels): sweeps already use one worker process per core, and on a shared, loaded machine a
  second thread often waits for a core.

Also numba's decorators as the kernel modules use them (``njit``, ``prange``: no-ops without
numba) and :data:`_NOALIAS`, the njit option that marks array arguments as not aliased.
"""
from __future__ import annotations

import os
import sys
from contextlib import contextmanager

ENV = "FUZZYCLOTH_KERNELS"
CHOICES = ("auto", "numba", "numpy")
#: below this many springs the serial kernels run (thread start-up outweighs the work)
PARALLEL_MIN_SPRINGS = 20_000


# libgomp's default spin before a waiting worker sleeps was too short on our loaded VM: each
# parallel region then waited a scheduler tick (~16 ms) for its second thread. Spin ~1 ms
# instead (set before numba loads its OpenMP layer; a user's own setting wins).
os.environ.setdefault("GOMP_SPINCOUNT", "2000000")
THREADS_ENV = "FUZZYCLOTH_THREADS"

try:  # numba is optional at run time: without it everything runs on the numpy reference
    import numba as _nb
    from numba import njit, prange
    HAVE_NUMBA = True
    _IMPORT_ERROR = None
except ImportError as _e:       # pragma: no cover - exercised in a subprocess test
    _nb = None
    HAVE_NUMBA = False
    _IMPORT_ERROR = _e
    prange = range

    def njit(*args, **kwargs):
        if args and callable(args[0]):
            return args[0]
        return lambda f: f


def _noalias_option() -> dict:
    """``{"noalias": True}`` for njit when this numba can take it, else ``{}``.

    numba compiles a function's array arguments as pointers that may alias, so a loop that stores
    to one array while it gathers from another (the control curve's cells, looked up by index) is
    not vectorised: the compiler cannot bound the gathered addresses to check them against the
    stores. numba's compiler has the flag that marks the arguments noalias (its parallel backend
    sets it); its njit does not expose it, so it is mapped here. Only kernels whose array arguments
    are never the same buffer take it (_controlled_row). Without the flag the kernel is the same
    code, slower, not different."""
    if not HAVE_NUMBA:
        return {}
    try:
        from numba.core.compiler import Flags
        from numba.core.cpu import CPUTargetOptions
        from numba.core.options import TargetOptions
        if not hasattr(Flags, "noalias"):
            return {}
        if not isinstance(getattr(CPUTargetOptions, "noalias", None), TargetOptions.Mapping):
            CPUTargetOptions.noalias = TargetOptions.Mapping("noalias")
        return {"noalias": True}
    except Exception:          # pragma: no cover - a numba whose internals moved
        return {}


_NOALIAS = _noalias_option()

_override: str | None = None
_noted = False


_chosen = None                 # the backend chosen from the environment (once: see fast())


def backend() -> str:
    """'numba' or 'numpy': the kernels the steppers use now. Reads FUZZYCLOTH_KERNELS and makes
    that the choice the steppers use (fast() chooses once, at the first step, by calling this)."""
    global _chosen
    choice = _override or os.environ.get(ENV, "auto").strip().lower() or "auto"
    resolved = _resolve(choice)
    if not _override:
        _chosen = resolved
    return resolved


def _resolve(choice: str) -> str:
    global _noted
    if choice not in CHOICES:
        raise ValueError(f"{ENV}={choice!r}: allowed values are {', '.join(CHOICES)}")
    if choice == "numpy":
        return "numpy"
    if not HAVE_NUMBA:
        if not _noted:
            _noted = True
            print(f"fuzzycloth: numba is not importable ({_IMPORT_ERROR}); the cloth runs on the "
                  f"numpy reference kernels (slower, same results). pip install numba for the fast path.",
                  file=sys.stderr)
        return "numpy"
    return "numba"


def fast() -> bool:
    """True when the numba kernels run. Called on every step: the environment is not read here
    (the backend is chosen once, by the first call, or again by an explicit backend())."""
    if _override:
        return _override == "numba"
    return (_chosen or backend()) == "numba"


@contextmanager
def use(kind: str):
    """Run the block with kernels ``kind`` ('numba' or 'numpy')."""
    global _override
    if kind not in ("numba", "numpy"):
        raise ValueError(f"kernels must be 'numba' or 'numpy', got {kind!r}")
    if kind == "numba" and not HAVE_NUMBA:
        raise RuntimeError("numba is not installed")
    old, _override = _override, kind
    try:
        yield
    finally:
        _override = old


def set_threads(n: int) -> None:
    """Threads the kernels use (numba.set_num_threads); 1 = the serial kernels."""
    global _threads_set
    _threads_set = True
    if HAVE_NUMBA:
        _nb.set_num_threads(int(n))


def threads() -> int:
    return int(_nb.get_num_threads()) if HAVE_NUMBA else 1

_threads_set = False


def _parallel(model) -> bool:
    if not _threads_set:
        env = os.environ.get(THREADS_ENV, "").strip() or "1"
        try:
            n = int(env)
        except ValueError:
            from ...errors import BadSetting
            raise BadSetting(THREADS_ENV, f"{env!r}: expected a whole number of threads") from None
        set_threads(max(1, min(n, _nb.config.NUMBA_NUM_THREADS)))
    return model.n_springs >= PARALLEL_MIN_SPRINGS and _nb.get_num_threads() > 1

