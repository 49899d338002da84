"""The small-signal stability check of a one-input design on a scene.

Near its operating point (an effective force of 0: the cloth at rest or at its loaded
equilibrium, where v = 0) a controlled step with a curve of slope r dt^2/m is symplectic Euler
with mass m/r. On the stiffest mode omega_max of the plant (the largest eigenvalue of M^-1 K,
scipy) it is stable while sqrt(r) omega dt <= 2 (sqrt(1 + zeta'^2) - zeta'), zeta' = sqrt(r)
c / (2 m omega): the scene's bound on r (`max_stable_ratio`). The check reads

* the design's **small-signal slope**: the slope of its curve across one step of its input
  grid either side of 0 (the rule file's `points` over the input universe: the resolution of
  the curve the step evaluates), in units of dt^2/m (each node's own mass; the median over the
  nodes), as the step sees it (the scene's scales and units applied);
* its **stated slope**: the least-squares gain over the middle half of the input range (the
  controller calibration a run reports), which can hide a steeper middle;
* the **bound** at rest and, with `loaded`, at the loaded static equilibrium (the springs
  stretched under gravity and the constant wind: stiffer, so a lower bound).

A slope above the bound is a step that amplifies small motions on the stiffest mode: it
jitters, whatever its error over a short run."""
from __future__ import annotations

import math

import numpy as np

def max_stable_ratio(omega: float, zeta: float, dt: float) -> float:
    """Largest slope ratio r (controller gain / (dt^2/m)) for which the linearised fuzzy step is
    stable on the mode omega: with gain r dt^2/m the step is symplectic Euler with mass m/r, i.e.
    omega' = omega sqrt(r), zeta' = zeta sqrt(r), stable while omega' dt <= 2 (sqrt(1 + zeta'^2) - zeta')."""
    from scipy.optimize import brentq

    def margin(q):   # q = sqrt(r)
        return 2.0 * (math.sqrt(1.0 + (zeta * q) ** 2) - zeta * q) - omega * q * dt
    if margin(4.0) >= 0:
        return 16.0
    return brentq(margin, 1e-9, 4.0) ** 2


def scene_bound(scene, built, loaded: bool = True) -> dict:
    """{omega_rest, r_max_rest, omega_loaded, r_max_loaded (None without `loaded`)} of a scene."""
    from ..plant import diagnostics as diag
    from ..plant.forces import Drag
    model = built.model
    m = float(np.mean(model.mass))
    c = float(sum(d.c for d in model.force_terms(Drag)))
    out = {}
    states = [("rest", None)]
    if loaded:
        from ..scene.statics import static_equilibrium
        states.append(("loaded", static_equilibrium(scene, built)[0]))
    for name, x in states:
        omega = diag.omega_max(model, x, 0.0)
        zeta = c / (2 * m * omega) if omega > 0 else 0.0
        out[f"omega_{name}"] = omega
        out[f"r_max_{name}"] = max_stable_ratio(omega, zeta, float(scene.dt)) if omega > 0 else math.inf
    out.setdefault("omega_loaded", None)
    out.setdefault("r_max_loaded", None)
    return out


def design_slope(scene, built) -> dict:
    """{r_small_signal, r_small_signal_min, r_small_signal_max, r_stated, window} of the scene's
    fuzzy controller: its slope at the operating point and its least-squares gain, in dt^2/m."""
    model, ctl = built.model, built.controller
    dt = float(scene.dt)
    if built.watch is None or built.rules is None or len(built.rules.input_names) != 1:
        raise ValueError("the small-signal check reads the curve of a one-input rule file")
    lo, hi = built.watch.universe
    points = built.rules.variable(built.watch.input).points
    h = (hi - lo) / max(int(points) - 1, 1) / built.watch.input_scale
    f = np.zeros((model.n_nodes, 3))
    f[:, 0] = h
    slope = (ctl.act(f, dt)[:, 0] - ctl.act(-f, dt)[:, 0]) / (2 * h)
    r = slope * np.asarray(model.mass, dtype=float) / dt ** 2
    cal = built.calibration or {}
    return {"r_small_signal": float(np.median(r)), "r_small_signal_min": float(r.min()),
            "r_small_signal_max": float(r.max()), "r_stated": cal.get("ratio"), "window": float(h)}


#: what a linearised step can read: observations that are linear in the nodes' forces or velocities
LINEAR_OBSERVATIONS = ("effective_force", "neighbour_force", "force_laplacian", "velocity")


def surface_slopes(scene, built) -> dict:
    """{observation: (N,) slope per node} of a two-input design at its operating point (every input
    0): the partial derivative of the displacement against each observation, measured across one
    step of that input's grid either side of 0 (the other input at 0), in m per N for a force and
    in s for the velocity (dx per m/s)."""
    ctl, model = built.controller, built.model
    names = tuple(getattr(ctl, "observes", None) or ())
    if built.rules is None or len(names) != 2:
        raise ValueError("the surface check reads a two-input rule file")
    bad = [k for k in names if k not in LINEAR_OBSERVATIONS]
    if bad:
        raise ValueError(f"the small-signal check linearises {', '.join(LINEAR_OBSERVATIONS)}, not {bad[0]}")
    scales = dict(zip(ctl.input_names, getattr(ctl, "input_scales", (1.0,) * len(names))))
    zero = np.zeros((model.n_nodes, 3))
    out = {}
    for inp, name in zip(built.rules.input_names, names):
        var = built.rules.variable(inp)
        lo, hi = (float(u) for u in var.universe)
        h = (hi - lo) / max(int(var.points) - 1, 1) / float(scales.get(inp, 1.0))
        obs = {k: zero for k in names}
        up = ctl.act({**obs, name: zero + h}, float(scene.dt))[:, 0]
        down = ctl.act({**obs, name: zero - h}, float(scene.dt))[:, 0]
        out[name] = (up - down) / (2 * h)
    return out


def neighbour_operator(model, name: str):
    """The (N x N) sparse map from the nodes' forces to the observation `name` of them
    (control.observations: the structural neighbours' mean, or their Laplacian)."""
    import scipy.sparse as sp

    from ..control.observations import grid_neighbours
    ptr, idx = grid_neighbours(model.shape)
    count = np.diff(ptr)
    owner = np.repeat(np.arange(len(count)), count)
    adj = sp.csr_matrix((np.ones(len(idx)), (owner, idx)), shape=(len(count), len(count)))
    if name == "neighbour_force":
        return (sp.diags(1.0 / np.maximum(count, 1)) @ adj).tocsr()
    if name == "force_laplacian":
        return (adj - sp.diags(count.astype(float))).tocsr()
    raise ValueError(f"{name} is not a neighbours' observation")


def _operators(model, slopes: dict, free):
    """(G, B) on the free DOFs: dx = G f_eff' + B v, from {observation: (N,) slope}."""
    import scipy.sparse as sp
    n = model.n_nodes
    g = sp.csr_matrix((n, n))
    b = np.zeros(n)
    for name, s in slopes.items():
        s = np.broadcast_to(np.asarray(s, dtype=float), (n,))
        if name == "effective_force":
            g = g + sp.diags(s)
        elif name == "velocity":
            b = b + s
        else:
            g = g + sp.diags(s) @ neighbour_operator(model, name)
    g3 = sp.kron(g, sp.eye(3)).tocsr()[free][:, free]
    return g3, sp.diags(np.repeat(b, 3)[free])


def _jacobians(model, x):
    """(K_x, K_v) = (dF/dx, dF/dv) on the free DOFs at positions x, at rest (v = 0, t = 0)."""
    import scipy.sparse as sp

    from ..plant.forces import total_jacobian
    x = np.asarray(x, dtype=float)
    free = np.flatnonzero(np.repeat(~model.pinned_mask(0.0), 3))
    jx, jv = total_jacobian(model, x, np.zeros_like(x), 0.0)
    zero = sp.csr_matrix((model.n_dofs, model.n_dofs))
    jx, jv = (zero if j is None else j.tocsr() for j in (jx, jv))
    return jx[free][:, free], jv[free][:, free], free


def step_matrix(model, x, dt: float, slopes: dict):
    """The linearised controlled step at the equilibrium x (v = 0, f_eff = 0) of a design whose
    displacement is dx = G f_eff' + B v (`slopes`: {observation: (N,) slope}), on the state
    (x, v, f_eff) of the free DOFs (control.stepper):

        f_eff' = f_eff + K_x x + K_v v,   x' = x + dx,   v' = dx / dt."""
    import scipy.sparse as sp
    kx, kv, free = _jacobians(model, x)
    g, b = _operators(model, slopes, free)
    gkx, gkv = g @ kx, g @ kv + b
    eye = sp.eye(kx.shape[0])
    return sp.bmat([[eye + gkx, gkv, g], [gkx / dt, gkv / dt, g / dt], [kx, kv, eye]]).tocsr()


def spectral_radius(matrix) -> float:
    """max |eigenvalue| of a (sparse) matrix, dense: the plain measure the bound is tested against."""
    a = matrix.toarray() if hasattr(matrix, "toarray") else np.asarray(matrix)
    return float(np.max(np.abs(np.linalg.eigvals(a))))


def flip_bound(model, x, dt: float, slopes: dict) -> float:
    """The largest factor s on all of a design's slopes at which no eigenvalue of its linearised
    step (`step_matrix`) has passed -1, where the stiffest modes leave the unit circle. An
    eigenvector with J z = -z has v = 2 x / dt, 2 f_eff = -(K_x + 2 K_v / dt) x and, with G = s G0,
    B = s B0, s (G0 H - 4 B0 / dt) x = 4 x, H = -(K_x + 2 K_v / dt): s = 4 / mu_max of that
    matrix. With one input (G0 = dt^2/m, B0 = 0) it is `max_stable_ratio` on omega_max; it is
    tested against the spectral radius of `step_matrix`, measured."""
    import scipy.sparse.linalg as spla
    kx, kv, free = _jacobians(model, x)
    g, b = _operators(model, slopes, free)
    p = (g @ (-(kx + (2.0 / dt) * kv)) - (4.0 / dt) * b).tocsr()
    if p.shape[0] <= 400:
        mu = np.linalg.eigvals(p.toarray())
    else:
        mu = spla.eigs(p, k=4, which="LR", return_eigenvectors=False, tol=1e-9, maxiter=20000)
    top = float(np.max(mu.real))
    return 4.0 / top if top > 0 else math.inf


def modal_radius(model, x, dt: float, slopes: dict):
    """rho(s): the spectral radius of `step_matrix` for a design of the node's own force and
    velocity with its slopes times s, mode by mode: with equal slopes on every node and dF/dv =
    -c I (drag; no spring damping) the step's blocks commute with the stiffness, so each
    eigenvalue k of -dF/dx gives the 3 x 3 step of one mode (x, v, f_eff). Tested against the
    dense spectral radius of `step_matrix`."""
    kx, kv, free = _jacobians(model, x)
    c = float(-kv.diagonal()[0]) if kv.shape[0] else 0.0
    g = np.atleast_1d(np.asarray(slopes.get("effective_force", 0.0), dtype=float))
    b = np.atleast_1d(np.asarray(slopes.get("velocity", 0.0), dtype=float))
    drag_only = abs(kv).sum() - abs(kv.diagonal()).sum() == 0 and np.ptp(kv.diagonal()) <= 1e-12 * max(1.0, abs(c))
    if set(slopes) - {"effective_force", "velocity"} or np.ptp(g) > 0 or np.ptp(b) > 0 or not drag_only:
        raise ValueError("the modal radius reads an own-force and velocity design with equal slopes on every node "
                         "and drag as the only velocity force")
    g, b = float(g[0]), float(b[0])
    k = np.linalg.eigvalsh(-0.5 * (kx + kx.T).toarray())

    def rho(s: float) -> float:
        gs, bs = s * g, s * b
        j = np.zeros((k.size, 3, 3))
        j[:, 0, 0], j[:, 0, 1], j[:, 0, 2] = 1 - gs * k, -gs * c + bs, gs     # x' = x + dx
        j[:, 1, 0], j[:, 1, 1], j[:, 1, 2] = -gs * k / dt, (-gs * c + bs) / dt, gs / dt   # v' = dx / dt
        j[:, 2, 0], j[:, 2, 1], j[:, 2, 2] = -k, -c, 1.0                       # f_eff' = f_eff + F
        return float(np.max(np.abs(np.linalg.eigvals(j))))
    return rho


def modal_bound(rho, start: float, tol: float = 1e-9) -> float:
    """The largest factor s with rho(s') <= 1 for every s' in (0, s] (0 if rho passes 1 at once),
    from a scan up to 2 max(1, start) refined by bisection."""
    grid = np.linspace(0.0, 2.0 * max(1.0, start), 201)[1:]
    prev = 0.0
    for s in grid:
        if rho(s) > 1.0 + tol:
            lo, hi = prev, s
            for _ in range(40):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if rho(mid) <= 1.0 + tol else (lo, mid)
            return lo
        prev = s
    return math.inf


def surface_check(scene, built, loaded: bool = True) -> dict:
    """The small-signal check of a two-input design: its partial slopes at the operating point
    (in dt^2/m for a force, in dt for the velocity; median over the nodes) and the largest factor
    on them (all together) that keeps its linearised step stable at rest and at the loaded
    equilibrium (`flip_bound`); the bounds on its own-force slope are that factor times it."""
    from ..plant import diagnostics as diag
    model = built.model
    dt = float(scene.dt)
    slopes = surface_slopes(scene, built)
    m = np.asarray(model.mass, dtype=float)
    unit = {k: (s / dt if k == "velocity" else s * m / dt ** 2) for k, s in slopes.items()}
    own = float(np.median(unit["effective_force"])) if "effective_force" in unit else None
    out = {"inputs": tuple(slopes), "slopes": {k: float(np.median(u)) for k, u in unit.items()},
           "r_small_signal": own, "r_small_signal_max": None if own is None else float(
               np.max(unit["effective_force"])), "r_stated": (built.calibration or {}).get("ratio")}
    states = [("rest", np.asarray(model.rest_positions, dtype=float))]
    if loaded:
        from ..scene.statics import static_equilibrium
        states.append(("loaded", static_equilibrium(scene, built)[0]))
    for name, x in states:
        s = flip_bound(model, x, dt, slopes)
        if "velocity" in slopes:    # a velocity slope can also lift slow modes out of the unit circle
            s = modal_bound(modal_radius(model, x, dt, slopes), s)
        out[f"omega_{name}"] = diag.omega_max(model, x, 0.0)
        out[f"factor_{name}"] = s
        out[f"r_max_{name}"] = None if own is None else s * own
    out.setdefault("omega_loaded", None)
    out.setdefault("factor_loaded", None)
    out.setdefault("r_max_loaded", None)
    out["stable_at_rest"] = out["factor_rest"] >= 1.0
    out["stable_loaded"] = None if out["factor_loaded"] is None else out["factor_loaded"] >= 1.0
    return out


def check(scene, built=None, loaded: bool = True) -> dict:
    """The design's slopes, the scene's bounds and the verdict (`stable_at_rest`, `stable_loaded`):
    a one-input curve's slope against `max_stable_ratio`, a two-input surface by `surface_check`."""
    from ..scene.build import build
    built = built or build(scene)
    if built.rules is not None and len(built.rules.input_names) == 2:
        return surface_check(scene, built, loaded)
    out = {**design_slope(scene, built), **scene_bound(scene, built, loaded)}
    r = out["r_small_signal_max"]
    out["stable_at_rest"] = r <= out["r_max_rest"]
    out["stable_loaded"] = None if out["r_max_loaded"] is None else r <= out["r_max_loaded"]
    return out


def describe(c: dict, dt: float) -> str:
    """One paragraph: the slopes against the bounds, and the verdict."""
    def verdict(ok):
        return "stable" if ok else "UNSTABLE (the step amplifies small motions on the stiffest mode)"
    if "slopes" in c:
        parts = ", ".join(f"{k} {v:.3g} {'dt' if k == 'velocity' else 'dt²/m'}" for k, v in c["slopes"].items())
        at = [("at rest", c["omega_rest"], c["factor_rest"], c["stable_at_rest"])]
        if c["factor_loaded"] is not None:
            at.append(("at the loaded equilibrium", c["omega_loaded"], c["factor_loaded"], c["stable_loaded"]))
        return (f"small-signal slopes at the operating point (every input 0): {parts}; " + "; ".join(
            f"{name} (ω_max = {om:.4g} rad/s) its linearised step stays stable up to {f:.3g}x these slopes"
            + ("" if c["r_small_signal"] is None else f" (own-force slope r ≤ {f * c['r_small_signal']:.3g})")
            + f": {verdict(ok)}" for name, om, f, ok in at))
    loaded = "" if c["r_max_loaded"] is None else (
        f"; at the loaded equilibrium ω_max = {c['omega_loaded']:.4g} rad/s, bound r ≤ {c['r_max_loaded']:.3g}: "
        f"{verdict(c['stable_loaded'])}")
    stated = "" if c["r_stated"] is None else f" (its stated least-squares slope over the middle half of its " \
                                              f"input range: {c['r_stated']:.3g})"
    return (f"small-signal slope r = {c['r_small_signal']:.3g} dt²/m at the operating point (F = 0 ± "
            f"{c['window']:.3g}){stated}; at rest ω_max = {c['omega_rest']:.4g} rad/s (ω_max dt = "
            f"{c['omega_rest'] * dt:.3g}), bound r ≤ {c['r_max_rest']:.3g}: {verdict(c['stable_at_rest'])}{loaded}")


def check_rules_on_scene(rules_path: str, scene: str, overrides=()) -> tuple[dict, str, str]:
    """(check, what was checked, its paragraph) of a rule file as the fuzzy step of a scene (a path
    or a shipped name, with --set overrides): `rules show --scene`."""
    from ..examples import resolve
    from ..scene.config import load_scene
    path = resolve(scene, "scene")
    sc = load_scene(path, ["stepper.method=fuzzy", f"stepper.controller.rules={rules_path}", "reference.method=none",
                           "outputs.plots=[]", *overrides])
    try:
        c = check(sc)
    except ValueError as e:
        from ..errors import InputError, Location, Problem
        raise InputError(Problem(Location("--scene"), f"{e}; {rules_path} has "
                                                      f"{len(sc.controller.spec.input_names)} inputs")) from None
    return c, f"{sc.name} (dt {sc.dt:g} s, {sc.cloth.rows} x {sc.cloth.cols} nodes)", describe(c, float(sc.dt))
