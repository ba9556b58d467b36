"""``ufss identify-study [--out DIR]``: the measurements of issue 3, reproducibly.

- Fig. 10 over seeds: convergence time (all parameters within 10 % of truth and inside
  +-3 sigma from then on) and final error, two and three parameters.
- Wild points: 2 % of depth samples replaced by +-20 sigma outliers; the batch U-D filter
  against the per-measurement EKF, each with the model's gate and without a gate.
- Word length: a 2-hour log through U-D in f64 and f32, the conventional covariance in f64
  and f32, Joseph in f32.
- Consistency: final parameter NEES over many seeds and the fraction with truth inside
  +-2 sigma.

Writes ``DIR/study.json`` and ``DIR/study.md``, prints the summary and where it wrote.
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path
from typing import Any

from .. import data
from ..io import staged_output
from .options import name, number, path

PARAMS2 = ["A12", "A13"]
PARAMS3 = ["A12", "A13", "B11"]
#: Most seeds a study option takes (a bound on the run time).
SEEDS_MAX = 10_000


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``identify-study`` sub-command.

    Parameters
    ----------
    subparsers
        The top-level parser's sub-parsers.
    """
    p = subparsers.add_parser(
        "identify-study",
        help="wild-point, word-length and consistency studies of the identifier",
    )
    p.add_argument("--out", type=path("an output directory"), default=Path("identify_study_out"),
                   help="output directory; default identify_study_out")
    p.add_argument("--model", type=name("a model file or name"), default="ufss_depth",
                   help="model TOML file, or a shipped model name: "
                        f"{data.help_names('models')}; default ufss_depth")
    p.add_argument("--seeds", type=number(int, "a number of seeds", 1, SEEDS_MAX), default=100,
                   help=f"seeds of the consistency study, 1 to {SEEDS_MAX}; default 100")
    p.add_argument("--wild-seeds", type=number(int, "a number of seeds", 1, SEEDS_MAX),
                   default=20, help=f"seeds of the wild-point study, 1 to {SEEDS_MAX}; default 20")
    p.add_argument("--fig10-seeds", type=number(int, "a number of seeds", 1, SEEDS_MAX),
                   default=20, help=f"seeds of the Fig. 10 runs, 1 to {SEEDS_MAX}; default 20")
    p.add_argument("--hours", type=number(float, "a log length in hours", 1.0 / 60.0, 24.0),
                   default=2.0,
                   help="word-length log length in hours (the option names its unit), 1/60 to "
                        "24; default 2")
    p.set_defaults(func=run)


def _stats(v: list[float]) -> dict[str, float]:
    a = [abs(x) for x in v]
    return {"mean_abs": statistics.fmean(a), "max_abs": max(a)}


def run(args: argparse.Namespace) -> int:
    """Run ``ufss identify-study``.

    Parameters
    ----------
    args
        Parsed arguments.

    Returns
    -------
    int
        Exit status.
    """
    from .. import _core
    from ..identify import _call, model_path, write_json

    model = str(model_path(args.model))
    doc: dict[str, Any] = {"model": args.model}
    lines: list[str] = [f"# Identifier study (`ufss identify-study`, model {args.model})", ""]

    # Fig. 10 over seeds
    for label, params, dur in (("two", PARAMS2, 600.0), ("three", PARAMS3, 900.0)):
        conv: list[float | None] = []
        errs: list[list[float]] = []
        inside3: list[bool] = []
        truth: list[float] = []
        for seed in range(10, 10 + args.fig10_seeds):
            r = _call(_core.ident_fig10, model, params, duration_s=dur, seed=seed)
            truth = [float(v) for v in r["truth"]]
            conv.append(r["convergence_s"])
            errs.append([float(v) for v in r["final_relative_error"]])
            inside3.append(all(abs(float(v)) <= 3 for v in r["final_error_sigmas"]))
        ok = [c for c in conv if c is not None]
        d = {
            "parameters": params,
            "truth": truth,
            "duration_s": dur,
            "seeds": args.fig10_seeds,
            "converged": len(ok),
            "converged_by_300s": sum(1 for c in ok if c <= 300),
            "convergence_s_median": statistics.median(ok) if ok else None,
            "convergence_s_max": max(ok) if ok else None,
            "final_rel_error_max_abs": [max(abs(e[i]) for e in errs) for i in range(len(params))],
            "final_truth_inside_3sigma": sum(inside3),
        }
        doc[f"fig10_{label}"] = d
        lines += [
            f"## Fig. 10, {label} parameters ({', '.join(params)}; truth {truth}; {dur:g} s; "
            f"seeds 10..{9 + args.fig10_seeds})",
            "",
            f"- converged in {d['converged']}/{args.fig10_seeds} runs, by 300 s in "
            f"{d['converged_by_300s']}; median {d['convergence_s_median']} s, max "
            f"{d['convergence_s_max']} s",
            "- final |relative error| max over seeds: "
            + ", ".join(f"{p} {100 * e:.2f} %" for p, e in zip(params, d["final_rel_error_max_abs"])),
            f"- truth inside +-3 sigma at the end: {sum(inside3)}/{args.fig10_seeds}",
            "",
        ]

    # Wild points
    for output in ("depth", "pitch"):
        w = _call(
            _core.ident_study, model, "wild", PARAMS2, seeds=args.wild_seeds, duration_s=600.0,
            seed0=100, fraction=0.02, sigma_multiple=20.0, output=output,
        )
        labels = [r["label"] for r in w["seeds"][0]["runs"]]
        wd: dict[str, Any] = {"seeds": args.wild_seeds, "duration_s": 600.0, "runs": {}}
        n_wild = [s["wild_points"] for s in w["seeds"]]
        lines += [
            f"## Wild points (2 % of {output} samples +-20 sigma; {args.wild_seeds} seeds x 600 s,"
            f" seeds 100..{99 + args.wild_seeds}; {statistics.fmean(n_wild):.1f} wild points per"
            " run)",
            "",
            "| filter | mean abs rel. err A12 | max | mean abs rel. err A13 | max | runs within"
            " 10 % | mean rejected | failures |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for j, lab in enumerate(labels):
            runs = [s["runs"][j] for s in w["seeds"]]
            e1 = _stats([r["relative_error"][0] for r in runs])
            e2 = _stats([r["relative_error"][1] for r in runs])
            within = sum(1 for r in runs if all(abs(e) < 0.1 for e in r["relative_error"]))
            rej = statistics.fmean(r["rejected"] for r in runs)
            fails = sum(1 for r in runs if r["failure"] is not None)
            wd["runs"][lab] = {"A12": e1, "A13": e2, "within_10pct": within,
                               "mean_rejected": rej, "failures": fails}
            lines.append(
                f"| {lab} | {100 * e1['mean_abs']:.2f} % | {100 * e1['max_abs']:.2f} % | "
                f"{100 * e2['mean_abs']:.2f} % | {100 * e2['max_abs']:.2f} % | "
                f"{within}/{len(runs)} | {rej:.1f} | {fails} |"
            )
        wd["mean_wild_points"] = statistics.fmean(n_wild)
        doc["wild_points" if output == "depth" else f"wild_points_{output}"] = wd
        lines.append("")

    # Word length
    dur = 3600.0 * args.hours
    for tau, tlabel in ((None, "model's tau"), (float("inf"), "tau = inf, random constants")):
        wl = _call(
            _core.ident_study, model, "wordlength", PARAMS2, duration_s=dur, seed0=0, tau_s=tau
        )
        by_label = {r["label"]: r for r in wl["runs"]}
        ref = by_label["U-D f64"]["estimate"]
        lines += [
            f"## Word length ({args.hours:g} h log, seed 0, {tlabel}; truth {wl['truth']})",
            "",
            "| filter | A12 | A13 | sigma A12 | rel. diff. to U-D f64 (max) | rel. err. to truth"
            " (max) | failure |",
            "|---|---|---|---|---|---|---|",
        ]
        wld: dict[str, Any] = {"duration_s": dur, "tau_s": tau, "runs": {}}
        for lab, r in by_label.items():
            est = r["estimate"]
            diff = max(abs(a - b) / abs(b) for a, b in zip(est, ref))
            err = max(abs(e) for e in r["relative_error"])
            fail = r["failure"]
            wld["runs"][lab] = {"estimate": est, "sigma": r["sigma"], "rel_diff_to_ud_f64": diff,
                                "rel_err": err, "failure": fail}
            lines.append(
                f"| {lab} | {est[0]:.6g} | {est[1]:.6g} | {r['sigma'][0]:.3g} | {diff:.2e} | "
                f"{err:.2%} | {'none' if fail is None else f't = {fail[0]:g} s: {fail[1]}'} |"
            )
        doc["wordlength" if tau is None else "wordlength_tau_inf"] = wld
        lines.append("")

    # Consistency
    variants = (
        ("consistency", False, float("inf"), None,
         "exact model, tau = inf (random constants), the model's Dt"),
        ("consistency_quantized", True, float("inf"), None,
         "12-bit quantized sensors, tau = inf, the model's Dt"),
        ("consistency_model_tau", False, None, None, "exact model, the model file's tau"),
        ("consistency_fine_dt", False, float("inf"), 50,
         "exact model, tau = inf, Dt = batch / 50 (1 Hz measurements kept)"),
    )
    for key, quant, tau, fine, vlabel in variants:
        c = _call(
            _core.ident_study, model, "consistency", PARAMS2, seeds=args.seeds,
            duration_s=600.0, seed0=1000, quantize=quant, tau_s=tau, fine_steps=fine,
        )
        nees = c["nees"]
        inside = c["inside_2sigma"]
        both = sum(1 for v in inside if all(v)) / len(inside)
        each = [sum(1 for v in inside if v[i]) / len(inside) for i in range(len(PARAMS2))]
        doc[key] = {"seeds": args.seeds, "duration_s": 600.0, "tau_s": tau, "quantized": quant,
                    "fine_steps": fine,
                    "nees_mean": statistics.fmean(nees), "fraction_both_inside_2sigma": both,
                    "fraction_inside_2sigma": each}
        half = 1.96 * 2 / args.seeds ** 0.5
        lines += [
            f"## Consistency ({args.seeds} seeds x 600 s, seeds 1000..{999 + args.seeds}; "
            f"{vlabel})",
            "",
            f"- final parameter NEES mean {statistics.fmean(nees):.3f} (2 expected for 2 "
            f"parameters; 95 % band for the mean of {args.seeds}: {2 - half:.2f} .. "
            f"{2 + half:.2f})",
            f"- truth inside +-2 sigma: A12 {each[0]:.0%}, A13 {each[1]:.0%}, both {both:.0%} "
            "(95.4 % expected per parameter)",
            "",
        ]

    text = "\n".join(lines)
    with staged_output(args.out) as tmp:
        write_json(tmp / "study.json", doc)
        (tmp / "study.md").write_text(text + "\n")
    print(text)
    print(f"wrote {args.out}/study.json, study.md")
    return 0
