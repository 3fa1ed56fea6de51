"""Where do the steps on irregular track come from?  (issue 5's irregular-track targets)

Run by hand:  python benchmarks/bench_steps.py [--duration T] [--json]

The case of ``bench_simulate.py`` (``loco6/curving`` on ``seed000_R1200`` at 100 km/h from
s0 = 60 m, brakes released), CVODES with the Simulator's defaults in the SX virtual machine,
``--duration`` s (default 2), on tracks that differ in one thing each from the German low
track of the benchmark (1000 m, seed 1, wavelengths 1-80 m, grid spacing 0.05 m):

* smooth track (no irregularities);
* the grid spacing of the rails' B-splines: 0.1 / 0.025 m (are the knots the limit?);
* the shortest wavelength: 2 / 5 / 20 m (is it the short waves?);
* one channel alone: vertical, alignment, cross level, gauge (which input?).

For each: steps, right-hand-side and Jacobian evaluations, error-test and convergence failures,
the last order, and the CPU time of the integration.  Then a diagnosis of the benchmark track:
a run at rtol 1e-9 / atol 1e-11 sampled every 0.5 ms (about the default run's step), and per
state the largest fifth difference over the error weight the default tolerances give it
(atol of its scaled state + rtol |x|): BDF of order 4, the order the default run settles at,
estimates its local error from that difference, so the states at the top are the ones whose
motion takes the steps.

Writes ``benchmarks/results/bench_steps.md`` (``--output`` for another file).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from bench_simulate import ROUTE, S0, VARIANT, VEHICLE, benchmark_case, machine, markdown
from solvers.equilibrium import newton_equilibrium
from solvers.irregularities import german_spectra, random_irregularity
from solvers.simulate import Simulator, state_names

RESULTS = Path(__file__).parent / "results" / "bench_steps.md"
LENGTH, SEED = 1000.0, 1


def cases():
    """(label, irregularity or None): the benchmark track and its one-change neighbours."""
    spectra = german_spectra("low")

    def track(**kw):
        chans = kw.pop("channels", None)
        return random_irregularity({c: spectra[c] for c in chans} if chans else spectra, LENGTH, SEED, **kw)
    yield "German low (the benchmark track)", track()
    yield "smooth", None
    for dx in (0.1, 0.025):
        yield f"grid spacing {dx:g} m", track(spacing=dx)
    for shortest in (2.0, 5.0, 20.0):
        yield f"wavelengths {shortest:g}-80 m", track(wavelengths=(shortest, 80.0))
    for c in ("vertical", "alignment", "cross_level", "gauge"):
        yield f"{c} alone", track(channels=[c])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=2.0, help="simulated seconds (default 2)")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--output", type=Path, default=RESULTS)
    args = parser.parse_args()
    info = machine()
    model, route, p, _ = benchmark_case()
    rows = []
    for label, irr in cases():
        sim = Simulator(model, route, irregularity=irr, chunk=int(round(args.duration / 0.01)))
        x0 = newton_equilibrium(model, p, sim.inputs(model.r(), S0, p)).state
        c0 = time.process_time()
        res = sim.run(args.duration, x0=x0, p=p, s0=S0, progress=False)
        cpu = time.process_time() - c0
        st = sim.integrator.stats()  # one call: the whole run is one chunk
        rows.append({"track": label, "status": res.status, "steps": res.stats["steps"], "rhs": res.stats["rhs"],
                     "jac": res.stats["jac"], "netfails": int(st.get("netfails", -1)),
                     "nncfails": int(st.get("nncfails", -1)), "order": int(st.get("qlast", -1)), "cpu_s": cpu})
        r = rows[-1]
        print(f"{label}: {r['steps']} steps, {r['netfails']} error-test / {r['nncfails']} convergence failures, "
              f"order {r['order']}, {cpu:.2f} s CPU", file=sys.stderr, flush=True)

    # the diagnosis: which states' motion the error test follows on the benchmark track
    irr = next(cases())[1]
    ref = Simulator(model, route, irregularity=irr)  # the default error weights
    tight = Simulator(model, route, irregularity=irr, rtol=1e-9, atol=1e-11, dt_out=0.0005, chunk=200)
    x0 = newton_equilibrium(model, p, tight.inputs(model.r(), S0, p)).state
    res = tight.run(0.6, x0=x0, p=p, s0=S0, progress=False)
    X = res.states[200:, :-1]  # after the first 0.1 s
    weight = ref.atol * ref.D[:-1] + ref.rtol * np.abs(X)
    score = (np.abs(np.diff(X, 5, axis=0)) / weight[5:]).max(axis=0)
    names = state_names(model)[0][:-1]
    top = [{"state": names[i], "score": float(score[i]), "max_abs": float(np.abs(X[:, i]).max())}
           for i in np.argsort(-score)[:12]]
    groups = {}
    for i, n in enumerate(names):
        body = n.split(".")[0].rstrip("0123456789")
        groups[body] = max(groups.get(body, 0.0), float(score[i]))

    if args.json:
        print(json.dumps({"machine": info, "duration": args.duration, "rows": rows, "top": top, "by_body": groups},
                         indent=1, default=str))
    lines = [["track", "steps", "RHS", "Jac", "error-test fails", "convergence fails", "last order", "CPU s"]]
    for r in rows:
        lines.append([r["track"], f"{r['steps']}", f"{r['rhs']}", f"{r['jac']}", f"{r['netfails']}",
                      f"{r['nncfails']}", f"{r['order']}", f"{r['cpu_s']:.2f}"])
    diag = [["state", "5th difference / error weight", "max abs over 0.5 s"]]
    diag += [[t["state"], f"{t['score']:.3g}", f"{t['max_abs']:.3g}"] for t in top]
    by_body = [["body kind", "largest score"]] + [[k, f"{v:.3g}"] for k, v in sorted(groups.items(), key=lambda kv: -kv[1])]
    text = [f"# bench_steps: {VEHICLE}/{VARIANT} on {ROUTE}, 100 km/h, {args.duration:g} s from s0 = {S0:g} m", "",
            f"`python benchmarks/bench_steps.py --duration {args.duration:g}` ({time.strftime('%Y-%m-%d')})", "",
            "Machine: " + ", ".join(f"{k} {v}" for k, v in info.items()), "",
            "CVODES with the Simulator's defaults (rtol 1e-6, atol 1e-8 m, speeds 100 atol), SX virtual machine, "
            "one run per track.", "", markdown(lines), "",
            "Diagnosis on the benchmark track: largest fifth difference at 0.5 ms over the default error weight, "
            "from a run at rtol 1e-9 (the states whose motion takes the steps).", "", markdown(diag), "",
            markdown(by_body), ""]
    args.output.write_text("\n".join(text))
    print(f"wrote {args.output}", file=sys.stderr)


if __name__ == "__main__":
    main()
