"""Compiled kernels for the cloth's hot loops (numba), and the switch between them and numpy.

The plain numpy code in :mod:`..forces`, :mod:`..steppers` and :mod:`fuzzycloth.control.stepper`
is the reference; every kernel here is tested against it to rounding (tests/plant/
test_kernels.py, tests/plant/test_stencil.py). The package, by concern:

* :mod:`.switch`: which kernels run (``FUZZYCLOTH_KERNELS``, :func:`use`) and on how many threads
  (``FUZZYCLOTH_THREADS``, :func:`set_threads`); numba's decorators, or no-ops without it;
* :mod:`.scratch`: buffers reused between steps and small constants, per model and thread;
* :mod:`.terms`: the model's force terms reduced to what the kernels read;
* :mod:`.springlist`: the general kernels, a spring pass then a node pass over a CSR adjacency;
* :mod:`.stencil_rows` and :mod:`.stencil`: the kernels of a regular grid (``model.stencil``),
  one pass over rows per step, n steps per compiled call;
* :mod:`.bundles`: what a compiled call is given, grouped (a step's parameters by named index,
  the grid, the curve's tables, a stencil call's buffers);
* :mod:`.curve`: the control curve's compiled lookup and its tables;
* :mod:`.implicit`: implicit Euler's linear system and its Krylov solver;
* :mod:`.finite`: the state check's NaN / inf scan;
* :mod:`.entry`: the entry points the forces and steppers call (stencil or spring list).

Every pass writes only its own rows, so the parallel kernels (``prange``) give results equal bit
for bit to the serial ones; the serial kernels run for small models, where starting threads costs
more than it saves (:data:`PARALLEL_MIN_SPRINGS`).
"""
from __future__ import annotations

from .switch import (CHOICES, ENV, HAVE_NUMBA, PARALLEL_MIN_SPRINGS, THREADS_ENV, _nb, _parallel, backend, fast,
                     njit, prange, set_threads, threads, use)
from .scratch import _EMPTY, _EMPTY_F, _NO_PINS, _c, _f, _per_model, _scratch
from .terms import KNOWN_TERMS, ExternalForces, external, generic_force, know, known_terms_only, static_terms
from .curve import (CURVE_SUB_BUCKETS, UNIFORM_CELLS, UNIFORM_HEAD, UNIFORM_MAX_UNCOVERED, _NO_BUCKET, _NO_DEAD,
                    _NO_TAB, _NO_UTAB, _clipped, _curve_exact, _curve_value, _uniform_cells, curve_index,
                    curve_slopes, curve_uniform, exact_curve, uniform_curve)
from .bundles import (N_PARAMS, NO_CURVE, NO_CURVE_PARAMS, P_CLIP_ERROR, P_DRAG, P_DT, P_G, P_GAIN, P_IN_SCALE,
                      P_NO_FIRE, P_OUT_SCALE, P_SCAN, P_U_HI, P_U_LO, P_WIND, CurveTables, Grid, Work, curve_params,
                      curve_tables, step_params)
from .springlist import (CONTROLLED_CURVE, CONTROLLED_LINEAR, CONTROLLED_OUTSIDE, FORWARD, GATHER, SYMPLECTIC,
                         _TINY_LENGTH, adjacency, adjacency_of)
from .finite import FINITE_SCAN_MIN, _count_nonfinite, all_finite
from .implicit import IMPLICIT_MAXITER, IMPLICIT_RTOL, implicit_solve, implicit_system
from .stencil_rows import (SCAN_ALL, SCAN_FEFF, SCAN_NONE, STENCIL_CURVE, STENCIL_FORWARD, STENCIL_GATHER,
                           STENCIL_LINEAR, STENCIL_OUTSIDE, STENCIL_PAD, STENCIL_SLOTS, STENCIL_SYMPLECTIC, _columns,
                           _controlled_row, _explicit_row, _offset_span, _stencil_rows, _zero_wrapped)
from .stencil import (_bands, _block_steps, _grid, _pin_flags, _slots, _stencil_block, _stencil_setup,
                      _stencil_sweep, _stencil_threads, stencil_steps)
from .entry import controlled_step, explicit_step, spring_forces, spring_lengths, total_force
