"""The labelled set: runs whose right outcome a physicist can tell, each with that label and why.

Each case is a base scene (`hang`: configs/hanging_cloth.yaml on a 6 x 6 grid, 1 s, no
reference unless a case asks; `flag`: configs/paper_flag.yaml, no reference; `pluck`: a 4 x 4
cloth in zero gravity, m = 0.01, structural k = 1e4, one node displaced by 0.05, the energy
criterion's reproducer), overrides, the label, and a one-line why.
`accuracy` (optional) is the accuracy class the case must also carry.
"""

from pathlib import Path

RULES = Path(__file__).resolve().parents[2] / "rules"
#: the shipped tunings as they were when these cases were measured (since regenerated in rules/)
DESIGNS = Path(__file__).resolve().parent / "designs"

PLUCK = """\
format: fuzzycloth/scene
version: 1
name: pluck
cloth: {grid: [4, 4], spacing: 1.0, mass: 0.01}
springs: {structural: {stiffness: 10000}}
pins: [{corner: top_left}, {corner: top_right}, {corner: bottom_left}, {corner: bottom_right}]
initial: {displace: [{node: [1, 1], by: [0.05, 0, 0]}]}
stepper: {method: forward_euler, dt: 0.0002, steps: 100}
probes: {nodes: [], quantities: [position]}
reference: {method: DOP853, rtol: 1.0e-10, atol: 1.0e-12}
outputs: {plots: []}
"""

HANG = ["cloth.grid=[6, 6]", "stepper.duration=1.0", "reference.method=none", "outputs.plots=[]",
        "probes.nodes=[]"]
FLAG = ["reference.method=none", "outputs.plots=[]", "outputs.cloth_times=[]", "probes.nodes=[]"]
PLAIN = ["stepper.controller=null"]


def hang(*sets):
    return ("hang", HANG + list(sets))


def flag(*sets):
    return ("flag", FLAG + list(sets))


def pluck(*sets):
    return ("pluck", list(sets))


STAB = ["cloth.grid=[8, 8]", "stepper.duration=1.0", "stepper.max_strain=6.2", "probes.nodes=[]", "outputs.plots=[]",
        "stepper.controller=null"]          # a map case of configs/studies/stability.yaml, with a reference


def stab(k, *sets):
    return ("hang", STAB + [f"springs.{f}.stiffness={k}" for f in ("structural", "shear", "bend")] + list(sets))


CASES = [
    # --- the plain steppers ---------------------------------------------------------------------
    dict(name="symplectic hanging dt 0.01", scene=hang("stepper.method=symplectic_euler", *PLAIN), label="ok",
         why="omega_max dt ~ 0.6 < 2: symplectic Euler is stable, and the cloth swings down under gravity"),
    dict(name="symplectic hanging long 5 s", scene=hang("stepper.method=symplectic_euler", *PLAIN,
                                                       "stepper.duration=5.0"), label="ok",
         why="a stable symplectic run stays stable: its energy error oscillates without drift"),
    dict(name="symplectic hanging 5 steps", scene=hang("stepper.method=symplectic_euler", *PLAIN,
                                                      "stepper.duration=null", "stepper.steps=5"), label="ok",
         why="a short stable run: nothing to flag"),
    dict(name="symplectic hanging dt 0.1", scene=hang("stepper.method=symplectic_euler", *PLAIN, "stepper.dt=0.1"),
         label="diverged", why="omega_max dt ~ 6 > 2: far past symplectic Euler's limit, it blows up within 1 s"),
    dict(name="forward Euler hanging dt 0.01", scene=hang("stepper.method=forward_euler", *PLAIN),
         label="unstable", why="forward Euler needs omega dt <= 2 zeta (~0.14 here, omega dt ~ 0.6): the fast "
                               "modes grow by |1 + mu dt| > 1 each step; within 1 s the energy triples (no NaN yet, "
                               "strain 4 < 5)"),
    dict(name="forward Euler hanging dt 0.01 3 s", scene=hang("stepper.method=forward_euler", *PLAIN,
                                                             "stepper.duration=3.0"),
         label="diverged", why="the same growth, run longer: the strain passes the scene's limit"),
    dict(name="forward Euler hanging dt 0.002 short", scene=hang("stepper.method=forward_euler", *PLAIN,
                                                                "stepper.dt=0.002", "stepper.duration=0.3"),
         label="ok", why="at omega dt ~ 0.12 < 2 zeta the drag outweighs forward Euler's gain: stable"),
    dict(name="implicit hanging dt 0.01", scene=hang("stepper.method=implicit_euler", *PLAIN), label="ok",
         why="implicit Euler is stable at any dt; it loses energy, which is not instability"),
    dict(name="implicit hanging dt 0.2", scene=hang("stepper.method=implicit_euler", *PLAIN, "stepper.dt=0.2"),
         label="ok", why="still stable at omega dt ~ 12: heavily damped (energy lost), never energy gained"),
    dict(name="symplectic strain limit 1 %", scene=hang("stepper.method=symplectic_euler", *PLAIN,
                                                       "stepper.max_strain=0.01"), label="diverged",
         why="the scene allows 1 % strain; the hanging cloth's static strain at the pins is far more"),
    dict(name="symplectic wind 1e6", scene=flag("stepper.method=symplectic_euler", *PLAIN,
                                                "forces.wind.force=[1e6,0,0]", "stepper.duration=0.05"),
         label="diverged", why="a 1e6 force per node tears every spring in the first step"),
    dict(name="heavy node symplectic", scene=hang("stepper.method=symplectic_euler", *PLAIN,
                                                  "cloth.heavy_nodes=[{node: [5, 5], mass: 300.0}]"), label="ok",
         why="a heavy node lowers omega_max; symplectic Euler stays stable and conservative"),
    dict(name="stretched x2 symplectic dt 0.001", scene=hang("stepper.method=symplectic_euler", *PLAIN,
                                                            "stepper.dt=0.001", "initial.stretch=2.0",
                                                            "stepper.duration=0.5"), label="ok",
         why="a stretched start is a large initial elastic energy that a stable stepper exchanges honestly"),
    dict(name="stretched x2 forward Euler dt 0.01", scene=hang("stepper.method=forward_euler", *PLAIN,
                                                              "initial.stretch=2.0"), label="diverged",
         why="forward Euler past its limit, from a stretched start: blows up"),
    dict(name="thrown 10 m/s symplectic", scene=hang("stepper.method=symplectic_euler", *PLAIN,
                                                     "initial.velocity=[0, 10, 0]", "stepper.duration=0.5"),
         label="ok", why="a large initial kinetic energy, pulled back by the pins: stable and conservative"),
    dict(name="pin released symplectic", scene=hang("stepper.method=symplectic_euler", *PLAIN,
                                                    "pins=[{corner: top_left}, {corner: top_right, release_at: 0.3}]"),
         label="ok", why="after the release the cloth falls; the gravity energy it releases is exchanged, not gained"),
    dict(name="pluck forward Euler", scene=pluck(), label="unstable",
         why="undamped, forward Euler is unstable at every dt: energy 25 -> 1e6 in 100 steps, with no NaN and "
             "no strain limit"),
    dict(name="pluck symplectic", scene=pluck("stepper.method=symplectic_euler"), label="ok",
         why="omega_max dt ~ 0.6 < 2: symplectic Euler keeps the energy within O(dt)"),
    dict(name="pluck implicit", scene=pluck("stepper.method=implicit_euler"), label="ok",
         why="implicit Euler damps the oscillation: energy lost, not gained"),
    dict(name="pluck forward Euler 10 steps", scene=pluck("stepper.steps=10"), label="unstable",
         why="undamped forward Euler multiplies a mode's energy by 1 + (omega dt)^2 per step (omega dt ~ 0.3-0.6): "
             "x2-x14 in 10 steps, already far more than the 25 J it was given"),
    dict(name="pluck symplectic dt 2e-5", scene=pluck("stepper.method=symplectic_euler", "stepper.dt=2e-5",
                                                      "stepper.steps=1000"), label="ok", accuracy="accurate",
         why="omega dt ~ 0.06: symplectic Euler's phase error (omega dt)^2/24 per radian is 1e-4"),
    # --- "wrong physics is ok": the outcome and the accuracy class beside it ---------
    dict(name="stability map symplectic k 10 dt 0.1", scene=stab(10, "stepper.method=symplectic_euler",
                                                                "stepper.dt=0.1"), label="ok", accuracy="poor",
         why="omega_max dt = 1.76 < 2: stable, but near the limit its fast modes are far off (18 % error)"),
    dict(name="stability map symplectic k 10 dt 0.001", scene=stab(10, "stepper.method=symplectic_euler",
                                                                  "stepper.dt=0.001"), label="ok", accuracy="accurate",
         why="omega_max dt = 0.018: symplectic Euler is accurate"),
    dict(name="stability map forward Euler k 100 dt 0.1", scene=stab(100, "stepper.method=forward_euler",
                                                                    "stepper.dt=0.1"), label="diverged",
         accuracy="wrong", why="strain 17 (implicit runs stay below 0.1) is past 3 x the static strain: a blow-up "
                               "(was 'ok' under the guessed limit 30)"),
    dict(name="flag fuzzy dt 0.01 vs reference", scene=("flag", ["stepper.duration=2.0", "probes.nodes=[]",
                                                                 "outputs.plots=[]", "outputs.cloth_times=[]"]),
         label="ok", accuracy="poor", why="the paper's own case: it runs, but its error is half of the flag's own "
                                          "motion (244x symplectic Euler's over 5 s)"),
    dict(name="flag symplectic dt 0.01 vs reference", scene=("flag", ["stepper.duration=2.0", "probes.nodes=[]",
                                                                      "outputs.plots=[]", "outputs.cloth_times=[]",
                                                                      *PLAIN, "stepper.method=symplectic_euler"]),
         label="ok", accuracy="accurate", why="the same flag, symplectic Euler: error < 1 % of the motion"),
    # --- the linear controller --------------------------------------------------------------------
    dict(name="linear default gain", scene=hang("stepper.method=linear", "stepper.controller={}"), label="ok",
         why="gain dt^2/m: exactly symplectic Euler"),
    dict(name="linear default gain heavy node", scene=hang("stepper.method=linear", "stepper.controller={}",
                                                           "cloth.heavy_nodes=[{node: [5, 5], mass: 300.0}]"),
         label="ok", why="gain dt^2/m per node: still symplectic Euler with a node 1000x heavier"),
    dict(name="linear gain 5x", scene=hang("stepper.method=linear", "stepper.controller={gain: 0.0016666667}"),
         label="wrong_speed", why="5 x dt^2/m moves the cloth at sqrt(5) = 2.2x its real speed (symplectic Euler "
                                  "at an effective dt of 0.022, still stable)"),
    dict(name="linear gain 10x", scene=hang("stepper.method=linear", "stepper.controller={gain: 0.003333333}"),
         label="diverged", why="10 x dt^2/m is symplectic Euler at dt_eff = 0.032: omega_max dt_eff ~ 2, its limit; "
                               "it blows past the strain limit"),
    dict(name="linear gain 0.1x", scene=hang("stepper.method=linear", "stepper.controller={gain: 0.00003333333}"),
         label="wrong_speed", why="0.1 x dt^2/m moves the cloth at 0.32x its real speed"),
    dict(name="linear gain 2x", scene=hang("stepper.method=linear", "stepper.controller={gain: 0.0006666667}"),
         label="ok", why="2 x dt^2/m is 1.41x real speed, inside the stated band [0.5, 2]"),
    # --- the fuzzy controller (the paper's rule base, calibrated for dt = 0.01, m = 0.3) ----------
    dict(name="fuzzy flag dt 0.01 calm", scene=flag("forces.wind.force=[0.2,0,0]", "stepper.duration=1.0"),
         label="ok", why="the rule base at the dt and mass it was designed for, in a light wind"),
    dict(name="fuzzy flag dt 0.1", scene=flag("stepper.dt=0.1", "forces.wind.force=[0.2,0,0]",
                                               "stepper.duration=1.0"), label="wrong_speed",
         why="the rule base has no dt in it: at dt 0.1 it moves the cloth at 0.1x its real speed"),
    dict(name="fuzzy flag dt 0.001", scene=flag("stepper.dt=0.001", "forces.wind.force=[0.2,0,0]",
                                                "stepper.duration=0.2"), label="wrong_speed",
         why="at dt 0.001 the same rule base moves the cloth 10x too fast"),
    dict(name="fuzzy hanging tri5 dt 0.001", scene=hang("stepper.controller.rules=" + str(RULES / "tri5.yaml"),
                                                        "stepper.dt=0.001", "stepper.duration=0.2"),
         label="wrong_speed", why="tri5 at dt 0.001 moves 9.9x real speed (was labelled ok)"),
    dict(name="fuzzy flag wind 200", scene=flag("forces.wind.force=[200,0,10]", "stepper.duration=2.0"),
         label="frozen", why="the rule inputs leave the universe and no rule fires: most of the flag stops"),
    dict(name="fuzzy flag wind 6", scene=flag("forces.wind.force=[6,0,1]", "stepper.duration=0.5"),
         label="frozen", why="a wind of 6 per node drives a third of the components past the universe (+-36), "
                             "where no rule fires: they stop"),
    dict(name="fuzzy flag wind 3", scene=flag("forces.wind.force=[3,0,0.5]", "stepper.duration=0.5"),
         label="saturated", why="a wind that pushes many effective forces past the outermost peaks (+-27), "
                                "not yet past the universe"),
    dict(name="fuzzy hanging thrown 10 m/s dt 0.001", scene=hang("initial.velocity=[0, 10, 0]", "stepper.dt=0.001",
                                                                 "stepper.duration=1.0"), label="frozen",
         why="the cloth never moves as a cloth; components stop for long stretches (was 'saturated, 0 "
             "frozen' at 1 s and 'frozen' at 0.95 s)"),
    dict(name="fuzzy hanging dt 0.01", scene=hang(), label="frozen",
         why="at 1 s the cloth hangs with 20 effective forces beyond the universe (+-36), where no rule of the paper's "
             "rule base fires: those components cannot move"),
    dict(name="fuzzy heavy node x1000 dt 0.01", scene=flag("forces.wind.force=[0.2,0,0]", "stepper.duration=1.0",
                                                           "cloth.heavy_nodes=[{node: [17, 8], mass: 300.0}]"),
         label="wrong_speed", why="the rule base's gain is dt^2/m of m = 0.3: the 300 kg node would move 31.5x too fast "
                                  "(its weight, 2943, is beyond the universe, so it is stuck too, but 7 stuck of 858 "
                                  "components is below the 5 % that makes a run frozen)"),
    dict(name="fuzzy heavy node x10 dt 0.01", scene=flag("forces.wind.force=[0.2,0,0]", "stepper.duration=1.0",
                                                         "cloth.heavy_nodes=[{node: [17, 8], mass: 3.0}]"),
         label="wrong_speed", why="the rule base's gain is dt^2/m of m = 0.3: the 3 kg node moves sqrt(10) = 3.2x "
                                  "too fast, while the others move at 1x (the mean mass would say 1.1x: ok)"),
    dict(name="fuzzy flag dt 0.03", scene=flag("stepper.dt=0.03", "stepper.duration=3.0"), label="frozen",
         why="paper.md: the fuzzy flag stops from dt 0.015 (frozen wins over its 0.33x speed)"),
    # --- numerical energy: drag that pushes, a cloth that keeps moving where the exact one settles -
    dict(name="fuzzy tuned across dt flag dt 0.03 5 s",
         scene=flag("stepper.controller.rules=" + str(DESIGNS / "tuned_across_dt_trial9.yaml"), "stepper.dt=0.03"),
         label="unstable", why="drag can only take energy out, yet its work is +34,000 J: the step moves nodes "
                               "against their own velocity frame after frame, and the flag ends with kinetic "
                               "energy 2,204 where implicit Euler and the exact solution have 4.6 (was 'ok (fair)')"),
    dict(name="fuzzy tuned dt 0.03 flag 10 s",
         scene=flag("stepper.controller.rules=" + str(DESIGNS / "tuned_dt003_trial140.yaml"), "stepper.dt=0.03",
                    "stepper.duration=10.0"),
         label="unstable", why="its small-signal slope is above the step's stability bound: over 10 s the jitter "
                               "grows and drag does positive work worth a fifth of all energy exchanged (was 'ok')"),
    dict(name="fuzzy tuned dt 0.03 flag mass 0.2",
         scene=flag("stepper.controller.rules=" + str(DESIGNS / "tuned_dt003_trial140.yaml"), "stepper.dt=0.03",
                    "cloth.mass=0.2"),
         label="unstable", why="a lighter cloth raises the slope's r dt^2/m past the bound: kinetic energy 209, "
                               "drag work +19,000 J (was 'ok')"),
    dict(name="implicit flag dt 0.03 5 s", scene=flag("stepper.method=implicit_euler", *PLAIN, "stepper.dt=0.03"),
         label="ok", why="implicit Euler damps, never pushes: no positive drag work, the energy balance negative"),
    dict(name="symplectic flag dt 0.015 5 s", scene=flag("stepper.method=symplectic_euler", *PLAIN,
                                                          "stepper.dt=0.015"),
         label="ok", why="omega_max dt below 2: stable, drag only takes energy out"),
]
