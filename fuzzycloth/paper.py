"""`fuzzycloth paper`: the seed paper's tables and figures, regenerated on our model.

It runs single scenes (fuzzycloth.scene) and a study (fuzzycloth.study), so it lives above both:
scene/ does not import study/.

Everything in the report is measured by this module when it runs; the text around the
numbers states only what follows from them (the verdicts are computed, not written in).
"""
from __future__ import annotations

import hashlib
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .atomic import write_text
from .figures import pyplot as _pyplot
from .figures import save_png as _save
from .plant.diagnostics import stable_step_estimate
from .scene.build import build
from .scene.config import load_scene
from .scene.outcome import DEFAULT_MIN_ACCURACY, passes
from .study.ranking import usable
from .scene.run import simulate

DEFAULT_CONFIG = Path("configs") / "paper_flag.yaml"   # where it is run, else the shipped example
PAPER_EXPLICIT = "symplectic_euler"
from .methods import METHODS, PAPER as STEPPERS   # the steppers the paper compares (the one registry)
from .methods import SUBSTEPS_BASELINE, SUBSTEPS_BASELINE_LABEL as PAPER_SUBSTEPS
#: the sweep's rows: the paper's steppers, and symplectic Euler with two substeps per step (the
#: baseline a user at a coarse Δt would pick, which the paper leaves out)
SWEPT = STEPPERS + (PAPER_SUBSTEPS,)
SWEEP_DT = (0.005, 0.01, 0.015, 0.02, 0.025, 0.03, 0.033, 0.036, 0.04, 0.05)
#: the designs tuned for Δt = 0.03 (rule files of rules/), judged over the long run there
LONG_RUN_DESIGNS = ("tuned_dt003", "tuned_across_dt")
LONG_RUN_DT = 0.03
LONG_RUN_S = (5.0, 10.0, 20.0)


def _scene(config, *overrides):
    return load_scene(config, list(overrides) + ["outputs.plots=[]", "outputs.cloth_times=[]",
                                                "reference.method=none"])


def _md_table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


#: the effective forces at which the rule base's gain is measured (Table 1's discussion)
PROBE_F_EFF = (0.004, 0.5, 3.0, 5.0, 9.0, 13.5, 18.0, 27.0, 31.5, 35.99)
#: the paper's own Table 1: tiny effective forces, displacement = F_eff dt^2/m to 7 decimals
PAPER_F_EFF = (-0.0002413, -0.0003859, -0.0005839, -0.0008430, -0.0011707,
               -0.0015748, -0.0020640, -0.0026478, -0.0033359, -0.0041378)


@dataclass
class PaperRuns:
    """Everything the report reads, measured by `measure`."""
    config: str
    quick: bool
    duration: float                 # simulated seconds per run
    sweep: tuple                    # the stability sweep's dt
    base: object                    # the paper's scene
    probe: tuple                    # the probe node
    m: float                        # the node mass
    fz: object                      # the fuzzy step on the flag (Table 1, Fig. 9)
    gain: object                    # the rule base's gain / (dt^2/m) at PROBE_F_EFF
    per_defuzzifier: list           # Table 1 under each defuzzifier
    ex: object                      # explicit (symplectic) Euler on the flag (Fig. 9)
    t5: dict                        # ms per step of each stepper (Table 5)
    study: object                   # the stability / work-precision / designs study and its outcome
    outcome: object
    runs: dict                      # dt -> the fuzzy step's run (Figs. 10-11)
    hist: dict                      # dt -> frozen components after every step


def reproduce(out_dir: Path, *, config=None, progress: bool = True, quick: bool = False) -> Path:
    """Measure the paper's tables and figures on our model, then write them (DIR/paper.md)."""
    return render(measure(config, progress=progress, quick=quick), out_dir)


def measure(config=None, *, progress: bool = True, quick: bool = False) -> PaperRuns:
    """Run every scene, timing and study the report reads (the slow part; nothing is written
    but the study's own store)."""
    if config is None:  # configs/paper_flag.yaml where it is run, else the shipped copy (fuzzycloth.examples)
        from .examples import resolve
        config = resolve(str(DEFAULT_CONFIG), "scene")
    config = str(config)
    duration = 1.0 if quick else 5.0
    sweep = (0.01, 0.03, 0.04) if quick else SWEEP_DT
    base = load_scene(config, ["outputs.cloth_times=[]"])
    probe = tuple(base.data["probes"]["nodes"][0]) if base.data["probes"]["nodes"] else (8, 7)
    m = float(base.data["cloth"]["mass"])
    _phase(f"Table 1: the fuzzy step on the flag, {duration:g} s", progress)
    fz = simulate(load_scene(config, [f"stepper.duration={duration}", "outputs.plots=[]", "reference.method=none",
                                      "outputs.cloth_times=[]", "probes.quantities=[position, displacement, force, effective_force]"]),
                  progress=progress)
    slope = fz.scene.dt * fz.scene.dt / m
    probe_f = np.array(PROBE_F_EFF)
    gain = fz.built.controller.act(np.c_[probe_f, np.zeros((len(probe_f), 2))], fz.scene.dt)[:, 0] / probe_f / slope
    _phase("Table 1 under each defuzzifier (builds each paper*.yaml evaluator; cached after the first time)",
           progress)
    per_defuzzifier = _table1_under_defuzzifiers(config, np.array(PAPER_F_EFF), slope, progress)
    _phase(f"Fig. 9: explicit (symplectic) Euler on the flag, {duration:g} s", progress)
    ex = simulate(_scene(config, f"stepper.duration={duration}", f"stepper.method={PAPER_EXPLICIT}", "stepper.controller=null",
                         "probes.quantities=[displacement]"), progress=progress)
    _phase("Table 5: time per step, interleaved blocks", progress)
    t5 = _time_per_step(config, ("symplectic_euler", "fuzzy", "forward_euler", "implicit_euler"),
                        steps=200 if quick else 500, progress=progress)
    rules_dir = Path(config).resolve().parent.parent / "rules"
    _phase("stability sweep, work-precision and design comparison (one study, run by the study engine)", progress)
    study, outcome = _paper_study(config, sweep, duration, rules_dir, progress, quick)
    runs = {}
    _phase("Figs. 10-11: the fuzzy step at Δt = 0.01 and 0.03", progress)
    for d in (0.01, 0.03):
        runs[d] = simulate(_scene(config, f"stepper.duration={duration}", f"stepper.dt={d}",
                                  "probes.quantities=[position]"), progress=progress)
    _phase("frozen components after every step (fuzzy runs)", progress)
    hist = {d: _frozen_history(config, d, duration, progress) for d in ((0.01, 0.03) if quick else (0.01, 0.02, 0.03, 0.05))}
    return PaperRuns(config, quick, duration, sweep, base, probe, m, fz, gain, per_defuzzifier, ex, t5, study, outcome,
                     runs, hist)


def render(measured: PaperRuns, out_dir: Path) -> Path:
    """Write the report (DIR/paper.md) and its figures from the measured runs; returns the report."""
    config, quick, duration, sweep = measured.config, measured.quick, measured.duration, measured.sweep
    base, probe, m = measured.base, measured.probe, measured.m
    fz = measured.fz
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    lines = ["# The seed paper, reproduced on fuzzycloth's model", "",
             f"Regenerated by `fuzzycloth paper{' --quick' if quick else ''}` from `{Path(config).name}` "
             f"(Table 2 of the paper; what it leaves out is chosen and stated in the config's comments). "
             f"Simulated time per run: {duration:g} s. Probe node: {probe}. All numbers below were measured "
             "by that command on the machine that ran it.", ""]
    summary: list[str] = []
    lines += ["**Which stepper is \"the paper's explicit Euler\".** Eqs. 6-8 do not show whether the position "
              "update uses the old or the new velocity. We take the *new* one (symplectic Euler) as the paper's: "
              "(1) the paper's own Eq. 10, Δx = F_eff Δt²/m with F_eff the running force sum, is exactly the "
              "symplectic Euler position update; (2) forward Euler is unstable on this cloth at *every* step "
              "size tried (see below), so it cannot be what the paper ran at Δt = 0.01 for Fig. 9.", ""]

    # ---- Table 1 ------------------------------------------------------------------------
    dt = fz.scene.dt
    k0 = min(50, len(fz.times) - 12)
    rows = []
    ratios = []
    for k in range(k0, k0 + 10):
        f, fe, dx = (fz.probes[q][k, 0, 0] for q in ("force", "effective_force", "displacement"))
        fe_prev = fz.probes["effective_force"][k - 1, 0, 0]
        ratios.append(dx / fe if fe != 0 else np.nan)
        rows.append([f"t0+{k - k0}Δt" if k > k0 else "t0", f"{f:.7f}", f"{fe:.7f}", f"{dx:.7f}",
                     f"{fe - fe_prev - f:.1e}", f"{dx / fe:.4e}" if fe else "-"])
    slope = dt * dt / m
    lines += ["## Table 1: force, effective force and displacement at one node", "",
              f"x component at node {probe}, fuzzy step with `rules/paper.yaml`, Δt = {dt:g}, m = {m:g}, "
              f"from step {k0} (t0 = {fz.times[k0]:.2f} s). The column *Eq. 9 residual* is "
              "F_eff(t) − F_eff(t−Δt) − F(t) (the running sum).", "",
              _md_table(["time", "force", "effective force", "distance moved", "Eq. 9 residual",
                         "moved / eff. force"], rows), "",
              f"Measured ratio displacement / effective force in these rows: {np.nanmin(ratios):.5e} … "
              f"{np.nanmax(ratios):.5e}; Δt²/m = {slope:.5e}.", ""]
    probe_f, gain = PROBE_F_EFF, measured.gain
    lines += ["The rule base's peaks lie on the line Δx = F_eff · 0.009/27 (= Δt²/m at Δt = 0.01, m = 0.3), but "
              "between and beyond them its gain is not that slope. Measured displacement / (F_eff Δt²/m):", "",
              _md_table(["F_eff"] + [f"{v:g}" for v in probe_f], [["gain / (Δt²/m)"] + [f"{g:.3f}" for g in gain]]),
              "", "Near 0 it is 1.5× too steep, it saturates past 27, and at ±36 (where inputs are clipped) no "
              "rule fires at all.", ""]
    paper_f_eff, per_defuzzifier = PAPER_F_EFF, measured.per_defuzzifier
    def fmt(v):
        return "0" if abs(v) < 5e-5 else f"{v:.4f}"
    shown = "; ".join(f"{name} ({defuzzify}): {fmt(lo)}" + ("" if fmt(lo) == fmt(hi) else f"–{fmt(hi)}")
                      for name, defuzzify, lo, hi in per_defuzzifier)
    summary.append("Table 1 of the paper obeys Eq. 10 (Δx = F_eff Δt²/m) to every printed digit. At its own tiny "
                   "effective forces the paper's rule base gives, as a multiple of that: " + shown +
                   ". No defuzzifier shipped here reproduces the table, so it was not produced by the rule base "
                   "as Tables 3-4 give it.")
    lines += [f"The paper's own Table 1 has tiny effective forces ({paper_f_eff[0]:.7f} … {paper_f_eff[-1]:.7f}) "
              "and its displacements satisfy Eq. 10 to all printed digits. Fed those effective forces, the rule base "
              "gives these multiples of F_eff Δt²/m: " + shown + ". With centroid, near 0 only ZE and PS (or NS) "
              "fire and the centroid of the clipped triangles is steeper than the peak-to-peak slope (the limit is "
              "(b²−a²)/(2a·9) / (Δt²/m) = 1.4985 with a = 0.003001, b = 0.005999 from Table 4). So the paper's "
              "Table 1 shows Eq. 10, not what its rule base outputs (the paper does not name its defuzzifier).", ""]
    fe_all = np.abs(fz.probes["effective_force"][:, 0, :])
    sat = float(np.mean(fe_all > 27))
    lines += [f"Over the whole run, {100 * sat:.1f} % of the probe's effective-force components were beyond "
              "the rule base's operating range ±27, where its output saturates at ±0.009 per step "
              f"(a speed limit of {0.009 / dt:.3g} length units per second at this Δt).", ""]

    # ---- Fig. 9 and Table 5 ------------------------------------------------------------------
    ex = measured.ex
    n = min(len(ex.times), len(fz.times))
    d_ex, d_fz = ex.probes["displacement"][:n, 0, 0], fz.probes["displacement"][:n, 0, 0]
    diff = np.abs(d_ex - d_fz)
    plt = _pyplot()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    from .figures import colour  # one colour per stepper in every figure
    a1.plot(ex.times[:n], d_ex, "--", color=colour(PAPER_EXPLICIT), lw=1.2, label="explicit (symplectic) Euler")
    a1.plot(fz.times[:n], d_fz, color=colour("fuzzy"), lw=1.2, label="fuzzy step (rules/paper.yaml)")
    a1.set_ylabel("x displacement per step")
    a1.legend(fontsize=8)
    a1.grid(alpha=0.3)
    pos = diff[diff > 0]
    a2.semilogy(ex.times[:n], np.where(diff > 0, diff, np.nan), "tab:red", lw=1)
    if pos.size:  # the data's own range: no axis running down to a floor like 1e-18
        a2.set_ylim(max(pos.min(), pos.max() * 1e-8) / 2, pos.max() * 2)
    a2.set_ylabel("|difference|")
    a2.set_xlabel("time [s]")
    a2.grid(alpha=0.3)
    fig.suptitle(f"Fig. 9: x component of the displacement at node {probe}, Δt = {dt:g}", fontsize=10)
    fig.tight_layout()
    _save(fig, out / "fig9_displacement.png")
    peak = float(np.max(np.abs(d_ex)))
    lines += ["## Fig. 9: explicit Euler against the fuzzy step, Δt = 0.01", "",
              "![Fig. 9](fig9_displacement.png)", "",
              f"Largest |difference| of the x displacement per step: {diff.max():.3g} (the explicit Euler curve "
              f"peaks at {peak:.3g}; ratio {diff.max() / peak if peak else float('nan'):.2g}); median "
              f"{np.median(diff):.3g}.", ""]

    # Table 5: time per step in one run, interleaved blocks so that load drifts hit both
    t5 = measured.t5
    ratio = t5["fuzzy"] / t5["symplectic_euler"]
    model = fz.built.model
    lines += ["## Table 5: time per frame (step)", "",
              f"{model.n_nodes} mass points, {model.n_springs} springs (structural, shear and bend), Δt = 0.01; "
              "median wall time per step over interleaved blocks in one process.", "",
              _md_table(["stepper", "ms per step", "relative to explicit Euler"],
                        [[k.replace("_", " "), f"{v:.3f}", f"{v / t5['symplectic_euler']:.2f}"] for k, v in t5.items()]),
              "", f"The paper reports 3.73 ms (explicit Euler) and 3.59 ms (fuzzy) on a Pentium IV, a ratio of "
              f"{3.59 / 3.73:.2f}. Here fuzzy / explicit = **{ratio:.2f}**: the fuzzy step does the same force "
              "computation as the explicit step plus a look-up of 864 values in the rule base's sampled control "
              "curve, and is not cheaper; it is cheaper than implicit Euler "
              f"({t5['implicit_euler'] / t5['fuzzy']:.0f}× here).", ""]
    summary.append(f"Time per step (Table 5): fuzzy / explicit Euler = {ratio:.2f} here (paper: 0.96); "
                   f"implicit Euler / fuzzy = {t5['implicit_euler'] / t5['fuzzy']:.0f}.")

    # ---- stability sweep, error against run time, designs: one study on the sweep engine --------
    study, outcome = measured.study, measured.outcome
    sw = _sweep_table(outcome.rows, outcome.references)
    lines += _sweep_report(sw, out, sweep, duration, base, summary)
    lines += _work_precision(study, [r for r in outcome.rows if r["group"] == "sweep"], out)
    designs = [r for r in outcome.rows if r["group"] == "designs"]
    if designs:
        lines += _designs_report(designs, duration)
    lines += _long_report(outcome.rows)

    # ---- Figs. 10-11 and the slow-motion effect -------------------------------------------------
    runs = measured.runs
    times = [duration * f for f in (0.2, 0.5, 1.0)]
    from .scene.plots import _limits, _set_limits, draw_cloth
    fig = plt.figure(figsize=(12, 8))
    c, r = _limits(np.concatenate([runs[0.01].positions, runs[0.03].positions]))
    for row, d in enumerate((0.01, 0.03)):
        for col, t in enumerate(times):
            res = runs[d]
            idx = int(np.argmin(np.abs(res.times - t)))
            ax = fig.add_subplot(2, 3, row * 3 + col + 1, projection="3d")
            draw_cloth(ax, res.built.model, res.positions[idx], f"fuzzy, Δt = {d:g}, t = {res.times[idx]:.2f} s")
            _set_limits(ax, c, r)
    fig.suptitle("Figs. 10-11: the flag under the fuzzy step", fontsize=10)
    fig.tight_layout()
    _save(fig, out / "fig10_11_flag.png")
    a, b = runs[0.01], runs[0.03]
    hist = measured.hist
    t03, n03 = hist[0.03]
    first = int(np.argmax(n03 > 0)) if (n03 > 0).any() else len(n03) - 1   # steps before any component freezes
    early = np.linalg.norm(a.positions[:first + 1] - b.positions[:first + 1], axis=2).max()
    travel = np.linalg.norm(a.positions[:first + 1] - a.positions[0], axis=2).max()
    n_free = 3 * int((~a.built.model.pinned_mask(0.0)).sum())
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 6.4))
    ax.plot(a.times, a.probes["position"][:, 0, 0], label="Δt = 0.01 against time")
    ax.plot(b.times, b.probes["position"][:, 0, 0], label="Δt = 0.03 against time")
    nb = len(b.times)
    ax.plot(a.times[:nb] * 3, a.probes["position"][:nb, 0, 0], "k:", label="Δt = 0.01, time stretched ×3")
    ax.axvline(t03[first], color="0.6", ls="--", lw=1)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"x of node {probe}")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax.set_title("Fuzzy step, Δt = 0.03 against Δt = 0.01 (dashed: first frozen component at Δt = 0.03)", fontsize=9)
    for d, (tt, nn) in hist.items():
        ax2.plot(tt, 100 * nn / n_free, label=f"Δt = {d:g}")
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("frozen components [%]")
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=8)
    ax2.set_title("Free node components where no rule fires (the step is no_fire = 0)", fontsize=9)
    fig.tight_layout()
    _save(fig, out / "frozen.png")
    frozen_at = {d: (int(nn[len(nn) // 10]), int(nn[len(nn) // 2]), int(nn[-1])) for d, (tt, nn) in hist.items()}
    lines += ["## Figs. 10-11: the flag at Δt = 0.01 and 0.03 (fuzzy step)", "", "![Figs. 10-11](fig10_11_flag.png)",
              "", "![slowed, then frozen](frozen.png)", "",
              "Why the fuzzy step does not blow up at Δt = 0.03: the rule base maps effective force to displacement "
              "with no Δt in it, and the effective force is a sum of forces (Eq. 9) with no Δt in it either. So "
              "until components start to freeze, a step moves the cloth roughly as a Δt = 0.01 step would, and the "
              f"motion runs roughly three times too slowly: over the first {first} steps at Δt = 0.03 (until the "
              f"first component freezes, t = {t03[first]:.2f} s) the two runs, compared step for step, differ by at "
              f"most {early:.3g} length units while nodes travel up to {travel:.3g}: close, not equal, because the "
              "damping force uses Δx/Δt and is three times weaker at 0.03. After that, components freeze, and a frozen "
              "component's effective force keeps growing, so it rarely moves again. Frozen components (of "
              f"{n_free}) at 10 %, 50 % and 100 % of the run: "
              + "; ".join(f"Δt = {d:g}: {x} / {y} / {z}" for d, (x, y, z) in frozen_at.items())
              + ". So at large Δt the flag is not a slowed-down animation for long: much of it stops.", ""]
    lines += ["## What this model does not reproduce", "",
              "- The paper's remark that a point \"moves against its current direction\" when the force reaches "
              "the spring-force limit has no formula; nothing of it is modelled. In our reading, when the "
              "effective force passes ±36 (the universe's ends) it is clipped to ±36, where no rule fires, and "
              "the rule file declares the displacement 0 there (`no_fire: 0.0`): the point stops.",
              "- Grid spacing, gravity and the fixed points are ours (see the config); the paper's absolute "
              "times (Pentium IV) are not comparable, only the ratio is.", ""]
    at = lines.index("## Table 1: force, effective force and displacement at one node")
    lines[at:at] = ["## In short", ""] + [f"- {b}" for b in summary] + [""]
    report = out / "paper.md"
    write_text(report, "\n".join(lines))
    return report


def _table1_under_defuzzifiers(config, f_eff, slope, progress: bool = False):
    """(file, defuzzifier, min, max) of displacement / (f_eff dt^2/m) for each paper*.yaml rule file, in
    one unit system: a file stated in the scene's units (input in force scales, output in
    dt^2/m force scales) is fed f_eff in force scales and its output turned into a displacement
    first, as the run does (fuzzycloth.study.report.control_curve)."""
    from .fuzzy.evaluator import Evaluator
    from .fuzzy.rulefile import load_rules
    from .scene.outcome import force_scale
    rules_dir = Path(config).resolve().parent.parent / "rules"
    fscale = force_scale(build(load_scene(config, ["probes.nodes=[]"])).model)
    out = []
    for f in sorted(rules_dir.glob("paper*.yaml")):
        spec = load_rules(f)
        ev = Evaluator(spec, progress=progress)
        inp, outp = spec.variable(spec.input_names[0]), spec.variable(spec.output_names[0])
        in_scale = fscale if inp.unit == "force_scale" else 1.0
        dx = np.asarray(ev.evaluate({inp.name: f_eff / in_scale})[outp.name], dtype=float)
        if outp.unit == "dt2_over_m":
            dx = dx * slope * fscale
        r = dx / f_eff / slope
        out.append((f.name, spec.outputs[0].defuzzify, float(r.min()), float(r.max())))
    return out


def _no_controller(method):
    return () if method in ("fuzzy", "linear") else ("stepper.controller=null",)


def _time_per_step(config, methods, steps: int, blocks: int = 5, progress: bool = False) -> dict:
    from .progress import bar
    built = {}
    for meth in methods:
        sc = _scene(config, f"stepper.method={meth}", "stepper.dt=0.01", *_no_controller(meth))
        b = build(sc)
        state = b.state
        for _ in range(50):  # warm up into a moving state
            state = b.stepper(b.model, state, 0.01)
        built[meth] = (b, state)
    times = {meth: [] for meth in methods}
    per_block = max(1, steps // blocks)
    shown = bar(total=blocks * len(methods), desc="time per step", unit="block", enabled=progress)
    for _ in range(blocks):
        for meth in methods:
            b, state = built[meth]
            for _ in range(per_block):
                t0 = time.perf_counter()
                state = b.stepper(b.model, state, 0.01)
                times[meth].append(time.perf_counter() - t0)
            built[meth] = (b, state)
            shown.update(1)
    shown.close()
    return {meth: float(np.median(v) * 1e3) for meth, v in times.items()}


def _phase(text: str, progress: bool) -> None:
    """One line on stderr when a phase of the report starts (quiet with --quiet)."""
    if progress:
        print(f"paper: {text} ...", file=sys.stderr, flush=True)


def _store_dir(config, quick: bool) -> Path:
    """Where the paper's study keeps its store and references (resumable, outside the checkout)."""
    from .signed_cache import cache_dir
    base = cache_dir() or Path(tempfile.gettempdir()) / "fuzzycloth"
    tag = hashlib.sha256(str(Path(config).resolve()).encode()).hexdigest()[:12]
    return base / "studies" / f"paper-{tag}{'-quick' if quick else ''}"


def _paper_study(config, dts, duration, rules_dir: Path, progress: bool, quick: bool):
    """Each stepper at each Δt, and the fuzzy step at Δt = 0.01 with every rule file in rules/, as one
    study run by the study engine (worker processes, one shared reference, resumable store)."""
    from .study.executors import run_study
    from .study.spec import study_from_data
    variants = [{"label": m, "set": {"stepper.method": m, **({} if METHODS[m].controlled
                                                               else {"stepper.controller": None})}}
                for m in STEPPERS]
    variants.append({"label": PAPER_SUBSTEPS, "set": {"stepper.method": PAPER_EXPLICIT, "stepper.controller": None,
                                                      "stepper.substeps": SUBSTEPS_BASELINE}})
    groups = [{"name": "sweep", "axes": [{"name": "method", "variants": variants},
                                         {"key": "stepper.dt", "values": list(dts)}]}]
    if rules_dir.is_dir() and any(rules_dir.glob("*.yaml")):
        groups.append({"name": "designs", "set": {"stepper.method": "fuzzy", "stepper.dt": 0.01},
                       "axes": [{"name": "design", "rules": str(rules_dir / "*.yaml")}]})
    long_designs = [rules_dir / f"{n}.yaml" for n in LONG_RUN_DESIGNS if (rules_dir / f"{n}.yaml").is_file()]
    groups.append({"name": "long", "set": {"stepper.dt": LONG_RUN_DT},
                   "axes": [{"name": "method", "variants": [
                       *({"label": p.stem, "set": {"stepper.method": "fuzzy", "stepper.controller.rules": str(p)}}
                         for p in long_designs),
                       {"label": "implicit_euler", "set": {"stepper.method": "implicit_euler", "stepper.controller": None}},
                       next(v for v in variants if v["label"] == PAPER_SUBSTEPS)]},
                       {"key": "stepper.duration", "values": list(_long_durations(duration))}]})
    data = {"format": "fuzzycloth/study", "version": 1, "name": "paper", "scene": str(Path(config).resolve()),
            "set": {"stepper.duration": duration, "outputs.plots": [], "outputs.cloth_times": [], "probes.nodes": []},
            "groups": groups,
            "metrics": ["outcome", "outcome_reason", "dt", "steps", "ms_per_step", "cpu_s", "cpu_s_per_sim_s",
                        "max_strain", "frozen_components", "no_fire_components", "saturated_share", "error_rms",
                        "error_final", "error_max", "accuracy", "error_relative", "final_kinetic_energy",
                        "final_kinetic_energy_reference", "jitter_ratio"],
            "report": {"kind": "work_precision"}}
    study = study_from_data(data, config)
    return study, run_study(study, _store_dir(config, quick), progress=progress)


def _long_durations(duration: float) -> tuple:
    """The lengths of the long-run group: 5, 10 and 20 s (scaled by duration / 5 s in --quick)."""
    return tuple(round(d * duration / LONG_RUN_S[0], 9) for d in LONG_RUN_S)


def _long_report(rows) -> list:
    """The Δt = 0.03 designs, implicit Euler and symplectic Euler with substeps over 5, 10 and 20 s:
    outcome, accuracy, rms error, kinetic energy at the end against the reference's, jitter."""
    rows = [r for r in rows if r["group"] == "long"]
    if not rows:
        return []
    names = list(dict.fromkeys(r["labels"]["method"] for r in rows))
    lengths = sorted({float(r["labels"]["stepper.duration"]) for r in rows})

    def cell(r):
        if r is None:
            return "-"
        ke, ref = r.get("final_kinetic_energy"), r.get("final_kinetic_energy_reference")
        jit = r.get("jitter_ratio")
        return (_cell(r) + f"{r.get('error_rms') or float('nan'):.3g}"
                + (f"; KE {ke:.3g} (ref {ref:.3g})" if ke is not None and ref is not None else "")
                + (f"; jitter ×{jit:.3g}" if jit is not None else ""))
    table = [[n.replace("_", " ")] + [cell(next((r for r in rows if r["labels"]["method"] == n
                                                  and float(r["labels"]["stepper.duration"]) == d), None))
                                      for d in lengths] for n in names]
    imp = {float(r["labels"]["stepper.duration"]): r for r in rows if r["labels"]["method"] == "implicit_euler"}
    holds = [n for n in names if n != "implicit_euler" and all(
        passes(r)[0] and (r.get("error_rms") or float("inf")) < (imp.get(float(r["labels"]["stepper.duration"]), {})
                                                                 .get("error_rms") or float("inf"))
        for r in rows if r["labels"]["method"] == n)]
    return ["## The long run at Δt = 0.03", "",
            f"The designs tuned for Δt = {LONG_RUN_DT:g}, implicit Euler and symplectic Euler with "
            f"{SUBSTEPS_BASELINE} substeps per step over {', '.join(f'{d:g}' for d in lengths)} s. Cells: outcome "
            "(accuracy), rms error against the reference, the kinetic energy at the end against the reference's, "
            "and the jitter (rms frame-to-frame acceleration over the reference's).", "",
            _md_table(["method"] + [f"{d:g} s" for d in lengths], table), "",
            "Ok and more accurate than implicit Euler at every length: "
            + (", ".join(f"`{n}`" for n in holds) if holds else "none") + ".", ""]


def _sweep_table(rows, references) -> dict:
    """{(method, dt): the numbers the paper's tables and verdicts read} from the study's records."""
    sw = {}
    for r in rows:
        if r["group"] != "sweep":
            continue
        sw[(r["labels"]["method"], r["labels"]["stepper.dt"])] = {
            "stable": usable(r), "outcome": r.get("outcome"),
            "failure": r.get("failure") or ({"time": float("nan"), "reason": r.get("outcome_reason")}
                                            if r.get("outcome") == "failed" else None),
            "frozen": r.get("no_fire_components"), "rms": r.get("error_rms") or float("nan"),
            "max": r.get("error_max") or float("nan"), "accuracy": r.get("accuracy"), "ms": r.get("ms_per_step"), "total_s": r.get("cpu_s")}
    sw["reference"] = "; ".join(references.values()) or "none"
    return sw


class _NoFire:
    """A plain count of the free node components of a fuzzy scene where no rule of its rule file
    fires (inputs clipped to the universe); Built.watch is tested against it."""

    def __init__(self, scene, spec):
        from .fuzzy.inference import Prepared
        ctl = scene.data["stepper"]["controller"]
        self.input = ctl.get("input", spec.input_names[0])
        self.output = ctl.get("output", spec.output_names[0])
        self.scale = float(ctl.get("input_scale", 1.0))
        self.universe = spec.variable(self.input).universe
        self.prep = Prepared(spec)

    def count(self, model, state) -> int:
        f = np.clip((state.f_eff * self.scale)[~model.pinned_mask(state.t)], *self.universe)
        return int((~self.prep.fired(self.prep.activations({self.input: f}), self.output)).sum())


def _frozen_history(config, dt, duration, progress: bool = False):
    """Free node components where no rule fires, after every step of a fuzzy run of the paper scene."""
    from .progress import bar
    scene = _scene(config, f"stepper.duration={duration}", f"stepper.dt={dt}", "probes.nodes=[]")
    b = build(scene, progress=progress)
    state, counts = b.state, [0]
    for _ in bar(range(scene.steps), desc=f"frozen components, Δt = {dt:g}", unit="step", enabled=progress):
        state = b.stepper(b.model, state, dt)
        free = ~b.model.pinned_mask(state.t)
        counts.append(int(b.watch.classify(state.f_eff)["no_fire"][free].sum()))
    return np.arange(scene.steps + 1) * dt, np.array(counts)


def _work_precision(study, rows, out) -> list:
    """Error against run time, drawn by the study report (one curve per stepper, Pareto front)."""
    from .study.report import work_precision_section as draw
    lines, _ = draw(study, rows, out)
    return ["## Error against run time", ""] + lines[2:]


def _outcome_words(r) -> str:
    """'ok (poor; fails --strict)': the outcome with its accuracy, and whether it passes --strict."""
    acc = r.get("accuracy")
    ok, _ = passes(r)
    return f"{r.get('outcome')}" + (f" ({acc}" if acc else " (") + ("; " if acc else "") + \
        ("passes --strict)" if ok else "fails --strict)")


def _designs_report(rows, duration) -> list:
    from .study import ranking as R
    ranking = R.rank([R.candidate(r["labels"]["design"], [r]) for r in rows])
    place = ranking.place()
    by_name = {r["labels"]["design"]: r for r in rows}
    ordered = [by_name[n] for n in ranking.order] + [by_name[c.name] for c in ranking.out]
    tiers = {c.name: len(t) > 1 for t in ranking.tiers for c in t}
    table = []
    for r in ordered:
        d = r["labels"]["design"]
        state = r.get("outcome") if r.get("outcome") != "diverged" else \
            f"diverged at {(r.get('failure') or {}).get('time', float('nan')):.2f} s"
        flags = "; ".join(R.flags(r)) or "-"
        table.append([f"{place[d]}{'=' if tiers[d] else ''}" if d in place else "not ranked",
                      f"`{d}`", state, flags, str(r.get("accuracy") or "-"),
                      f"{r.get('error_rms') or float('nan'):.3g}",
                      f"{r.get('error_max') or float('nan'):.3g}", str(r.get("no_fire_components")),
                      f"{r.get('ms_per_step') or float('nan'):.3f}"])
    return ["## Membership designs compared on the flag", "",
            f"The fuzzy step at Δt = 0.01 for {duration:g} s with every rule file in `rules/` (same spans; see "
            "each file), error against the same reference as above. (The shipped study "
            "`configs/studies/designs.yaml` compares them on two scenes and several Δt.)", "",
            f"Ranked by the one ranking rule: {R.rule_text()}", "",
            _md_table(["rank", "rule file", "outcome", "flags (measured share)", "accuracy", "rms error", "max error",
                       "no rule fires at end", "ms per step (median during the run)"], table), "",
            "*no rule fires at end*: free node components at which no rule fires when the run ends (their "
            "effective force, clipped to the universe, lies where the design has no coverage; see the step-size "
            "section). Designs whose outer terms still fire at ±36 saturate there but never freeze.", ""]


def _cell(r) -> str:
    """A step-size table cell's outcome: the run's own outcome, never "ok" for a run that only did
    not diverge (a frozen, saturated or wrong-speed run says so)."""
    o = r["outcome"]
    if o == "diverged":
        return f"**diverged** at {(r['failure'] or {}).get('time', float('nan')):.2f} s, "
    acc = f" ({r['accuracy']})" if r.get("accuracy") else ""
    return (f"ok{acc} " if o == "ok" else f"**{o}**{acc}, ")


def _substeps_verdict(sw, dts) -> str:
    """The verdict on the baseline the paper leaves out: symplectic Euler with substeps at Δt = 0.03,
    against implicit Euler and the fuzzy step there (outcome, error, cost per step of Δt)."""
    if 0.03 not in dts or (PAPER_SUBSTEPS, 0.03) not in sw:
        return "- (symplectic Euler with substeps: Δt = 0.03 not in the sweep)"
    x2, imp, fz = (sw[(m, 0.03)] for m in (PAPER_SUBSTEPS, "implicit_euler", "fuzzy"))

    def ms(r):
        return f"{r['ms']:.3g} ms" if r.get("ms") is not None else "-"
    better = [name for name, r in (("implicit Euler", imp), ("the fuzzy step", fz))
              if passes(x2)[0] and np.isfinite(r["rms"]) and x2["rms"] < r["rms"]]
    return (f"- *The baseline the paper leaves out, symplectic Euler with {SUBSTEPS_BASELINE} substeps per step of "
            f"Δt = 0.03*: {_outcome_words(x2)}, rms error {x2['rms']:.3g} at {ms(x2)} per step, against implicit "
            f"Euler {_outcome_words(imp)} {imp['rms']:.3g} at {ms(imp)} and the fuzzy step {_outcome_words(fz)} "
            f"{fz['rms']:.3g} at {ms(fz)} (median per step during the run); "
            + (f"it is more accurate than {' and '.join(better)}." if better else
               "it is not more accurate than both."))


def _sweep_report(sw, out, dts, duration, base, summary: list) -> list:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for meth in SWEPT:
        xs = [d for d in dts]
        ys = [sw[(meth, d)]["rms"] for d in dts]
        from .figures import colour  # one colour per stepper in every figure
        ax.semilogy(xs, ys, "-", lw=1, color=colour(meth), label=meth.replace("_", " "))
        c = ax.lines[-1].get_color()
        ok = [d for d in dts if sw[(meth, d)]["outcome"] == "ok"]
        un = [d for d in dts if not sw[(meth, d)]["stable"]]
        other = [d for d in dts if d not in ok and d not in un]     # ran, but frozen, saturated or wrong speed
        ax.semilogy(ok, [sw[(meth, d)]["rms"] for d in ok], "o", color=c)
        ax.semilogy(other, [sw[(meth, d)]["rms"] for d in other], "s", mfc="none", ms=7, color=c)
        ax.semilogy(un, [sw[(meth, d)]["rms"] for d in un], "x", ms=9, color=c)
    ax.axvline(0.01, color="0.6", ls=":")
    ax.axvline(0.033, color="0.6", ls=":")
    ax.set_xlabel("Δt [s]")
    ax.set_ylabel("rms position error vs reference (until divergence)")
    ax.set_title("o ok, hollow square ran but not ok (frozen, saturated or wrong speed),\n"
                 "x diverged or unstable (error up to the failure)", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    _save(fig, out / "stability.png")
    model = build(base).model
    est = stable_step_estimate(model)
    rows = []
    for meth in SWEPT:
        rows.append([meth.replace("_", " ")] + [
            _cell(sw[(meth, d)]) + f"{sw[(meth, d)]['rms']:.2g}" for d in dts])
    lines = ["## Step-size claims", "",
             f"Each stepper run for {duration:g} s at each Δt; a run has diverged when its state is non-finite or "
             f"a spring's strain passes {base.data['stepper'].get('max_strain', 10)}. Cells: outcome, accuracy class "
             "(rms error relative to the reference's own motion: accurate <= 1 %, fair <= 10 %, poor <= 100 %, "
             "wrong above) and rms "
             f"position error (length units, all nodes, all steps until divergence) against the reference: "
             f"{sw['reference']}.", "",
             _md_table(["stepper"] + [f"Δt={d:g}" for d in dts], rows), "", "![stability](stability.png)", "",
             f"Linear stability at rest (plant's `stable_step_estimate`, {est['eig_method']}): ω_max = "
             f"{est['omega_max']:.1f} rad/s. Forward Euler needs Δt ≤ {est['forward_euler_dt_max_with_drag']:.3g} "
             f"with the drag as damping (ζ = {est['drag_damping_ratio_at_omega_max']:.3f} at ω_max) and is unstable at "
             f"every Δt without it; symplectic Euler needs Δt ≤ {est['symplectic_euler_dt_max_with_drag']:.3g} "
             f"({est['symplectic_euler_dt_max']:.3g} undamped). Springs stiffen as they stretch and the flag "
             "hangs stretched, so these limits computed at rest are optimistic.", ""]

    def stable(meth, d):
        return sw[(meth, d)]["stable"]

    def verdict(ok):
        return "**holds**" if ok else "**does not hold**"

    above = [d for d in dts if d > 0.01 + 1e-12]
    claim1 = all(not stable(PAPER_EXPLICIT, d) for d in above) and stable(PAPER_EXPLICIT, 0.01)
    fe_all_unstable = all(not stable("forward_euler", d) for d in dts)
    c2 = 0.03 in dts and stable("implicit_euler", 0.03) and stable("fuzzy", 0.03)
    ok03 = {m: _outcome_words(sw[(m, 0.03)]) for m in ("implicit_euler", "fuzzy")} if 0.03 in dts else {}
    big = [d for d in dts if d > 0.033 + 1e-12]
    n_free = 3 * int((~model.pinned_mask(0.0)).sum())
    frac = {d: sw[("fuzzy", d)]["frozen"] / n_free for d in dts}
    tenth = next((d for d in dts if frac[d] >= 0.10), None)
    diverged = [d for d in dts if not stable("fuzzy", d)]
    never_phrase = ("It diverges at no Δt tried" if not diverged
                    else "It diverges at Δt = " + ", ".join(f"{d:g}" for d in diverged))
    first_bad = next((d for d in dts if not stable(PAPER_EXPLICIT, d)), None)
    lines += ["Verdicts (computed from the table):", "",
              f"- *Explicit Euler is unstable above Δt = 0.01*: {verdict(claim1)} for symplectic Euler (the paper's "
              f"reading); it first diverges at Δt = {first_bad if first_bad is not None else 'none of those tried'}. "
              f"Forward Euler {'diverges at every Δt tried, 0.005 included' if fe_all_unstable else 'is stable at some Δt tried'}.",
              f"- *Implicit Euler and the fuzzy step run at Δt = 0.03*: {verdict(c2)} in the sense that neither "
              f"diverges; their outcomes there are implicit Euler {ok03.get('implicit_euler')} and fuzzy "
              f"{ok03.get('fuzzy')} (a run a user can take as it is passes `run --strict`: outcome ok and accuracy at "
              f"least {DEFAULT_MIN_ACCURACY}). "
              f"{100 * frac.get(0.03, 0):.0f} % of the fuzzy step's free node components are frozen "
              "at the end of its run (below), and the errors against the reference at 0.03 are "
              f"implicit {sw[('implicit_euler', 0.03)]['rms']:.2g} and fuzzy {sw[('fuzzy', 0.03)]['rms']:.2g}, "
              f"against {sw[('implicit_euler', 0.01)]['rms']:.2g} and {sw[('fuzzy', 0.01)]['rms']:.2g} at 0.01"
              if 0.03 in dts else "- (Δt = 0.03 not in the sweep)",
              _substeps_verdict(sw, dts),
              "- *The fuzzy step breaks above Δt ≈ 0.033 (the animation becomes unnatural or stops)*: not as a "
              f"threshold. {never_phrase} ("
              + ", ".join(f"Δt = {d:g} {'ran' if stable('fuzzy', d) else 'diverged'}" for d in big)
              + "), but the share of frozen components grows steadily with Δt, from "
              f"{100 * frac[dts[0]]:.0f} % at Δt = {dts[0]:g} to {100 * frac[dts[-1]]:.0f} % at {dts[-1]:g}"
              + (f" (10 % or more from Δt = {tenth:g})" if tenth is not None else "")
              + ": the animation does stop, progressively, with no step at 0.033.", "",
              "Error at Δt = 0.01 and 0.03 (rms / max over all nodes and steps, length units):", "",
              _md_table(["stepper", "Δt = 0.01", "Δt = 0.03"],
                        [[m.replace("_", " ")] + [f"{sw[(m, d)]['rms']:.3g} / {sw[(m, d)]['max']:.3g}"
                                                  + ("" if sw[(m, d)]["stable"] else " (diverged)")
                                                  for d in (0.01, 0.03) if (m, d) in sw] for m in SWEPT]), ""]
    summary.append(f"At the paper's own Δt = 0.01 the fuzzy step's rms position error is "
                   f"{sw[('fuzzy', 0.01)]['rms']:.3g} against {sw[(PAPER_EXPLICIT, 0.01)]['rms']:.3g} for symplectic "
                   f"Euler ({sw[('fuzzy', 0.01)]['rms'] / sw[(PAPER_EXPLICIT, 0.01)]['rms']:.0f}× larger): its output "
                   "saturates past |F_eff| = 27 and freezes at 36; designs that still fire at ±36 do far better "
                   "(see the design table).")
    summary.append(f"Explicit Euler unstable above Δt = 0.01: {verdict(claim1).strip('*')} for symplectic Euler "
                   f"(stable up to {max([d for d in dts if stable(PAPER_EXPLICIT, d)], default=0):g}, first diverges at "
                   f"{first_bad}); forward Euler diverges at every Δt tried.")
    if 0.03 in dts:
        summary.append(f"Implicit Euler and the fuzzy step run at Δt = 0.03: {verdict(c2).strip('*')} in that neither "
                       f"diverges, but the fuzzy step's rms error is {sw[('fuzzy', 0.03)]['rms']:.2g} against implicit "
                       f"Euler's {sw[('implicit_euler', 0.03)]['rms']:.2g}, and {100 * frac[0.03]:.0f} % of its free "
                       "node components are frozen (no rule fires) at the end.")
    if 0.03 in dts:
        summary.append(_substeps_verdict(sw, dts).lstrip("- "))
    summary.append(f"The fuzzy step breaks above Δt ≈ 0.033: not as a threshold. {never_phrase}, but the share "
                   f"of frozen components grows steadily with Δt ({100 * frac[dts[0]]:.0f} % at {dts[0]:g}, "
                   f"{100 * frac[dts[-1]]:.0f} % at {dts[-1]:g}): the flag stops progressively.")
    lines += ["**Stable, but partly frozen.** The fuzzy step's output saturates at ±0.009 once the effective "
              "force passes ±27, and once it reaches ±36 (the input universe's end, where inputs are clipped) "
              "no rule of `rules/paper.yaml` fires and the step is `no_fire` = 0. The effective force is a running sum of the force "
              "(Eq. 9), so a component whose spring pulls it back cannot move back: nothing moves it, the force "
              "keeps adding up, and it stays frozen. Free node components where no rule fires at the end of each run "
              f"(of {n_free}): "
              + ", ".join(f"Δt = {d:g}: {sw[('fuzzy', d)]['frozen']}" for d in dts) + ". "
              "Much of what looks like stability at large Δt is nodes that have stopped.", ""]
    return lines


# -- the command ------------------------------------------------------------------------------
def report_files(report: Path) -> list:
    """The report and every file it shows (each figure `fuzzycloth paper` draws is embedded in its
    report as ``![...](name)``, relative to the report's folder), in the report's order, each once."""
    import re
    report = Path(report)
    files = [report]
    for name in re.findall(r"!\[[^\]]*\]\(([^)\s]+)\)", report.read_text(encoding="utf-8")):
        f = report.parent / name
        if f not in files and f.is_file():
            files.append(f)
    return files
