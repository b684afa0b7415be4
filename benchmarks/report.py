"""Printing one run's tables, writing its outputs (``bench.json``, ``model_errors.json``,
``benchmarks.md``) and drawing its figures."""

from __future__ import annotations

from benchmarks.common import fmt_rate, json_default, us_per_005_t0
from benchmarks.targets import model_error_rows

def print_all(res: dict) -> None:
    """Every section's tables, then the targets."""
    if "oracle" in res:
        from benchmarks import oracle as bench_oracle

        print("=" * 100)
        bench_oracle.print_rows(res["oracle"]["rows"])
        s = res["oracle"]["stability"]
        print(
            f"stability oracle (paper's states): three lowest omega^2 {s['three_lowest_us']:.0f}"
            f" us, lowest {s['lowest_us']:.0f} us, is_stable {s['is_stable_us']:.0f} us, "
            f"spectral {s['spectral_us']:.0f} us"
        )
    if "speed_error" in res:
        from benchmarks import speed_error as bse

        print("=" * 100)
        bse.print_report(res["speed_error"])
    if "model" in res:
        from benchmarks import model as bm

        print("=" * 100)
        mod = dict(res["model"])
        bm._print(mod)
        print(f"  (tip errors against {mod['reference']})")
    if "peers" in res:
        from benchmarks import peers as bp

        print("=" * 100)
        bp.print_report(res["peers"])
    if "envs" in res:
        print("=" * 100)
        for r in res["envs"]["rows"]:
            if "render_ms_per_frame_400x400" in r:
                print(f"render: {r['render_ms_per_frame_400x400']:.3f} ms per 400x400 frame")
                continue
            print(
                f"{r['env']:26s} {r['model']:11s} single {r['single_steps_per_s']:9.0f}/s "
                f"(wrapped {r['wrapped_steps_per_s']:8.0f}/s, kernel "
                f"{r['kernel_steps_per_s']:9.0f}/s, overhead {r['python_overhead_us']:5.2f} "
                f"us)  batched 64: {r['batched_64_steps_per_s']:9.0f}/s  1024: "
                f"{r['batched_1024_steps_per_s']:9.0f}/s  [{r['threads']} threads]"
            )
        if "batch" in res["envs"]:
            from benchmarks import env_batch

            env_batch.print_report(res["envs"]["batch"])
    if "threading" in res:
        print("=" * 100)
        th = res["threading"]
        print(f"threading ({th['note']}), rod-steps/s, best of {th['rounds']} round(s):")
        for v in th["variants"]:
            print(
                f"  {v['label']:62s} 2 threads {fmt_rate(v['best_two']):>9s}  1 thread "
                f"{fmt_rate(v['best_one']):>9s}  [layer {v['layer']}; cores busy before: "
                f"{v.get('busy_cores_before')}]"
            )
    print("=" * 100)
    print(
        f"targets ({'quick' if res['quick'] else 'full'} run, {res['wall_s']:.0f} s, load "
        f"average {res['machine_start']['load_average']} -> "
        f"{res['machine_end']['load_average']}):"
    )
    if res.get("section_wall_s"):
        print(
            "  sections [s]: " + ", ".join(f"{k} {v:.1f}" for k, v in res["section_wall_s"].items())
        )
    for t in res["targets"]:
        met = {True: "met", False: "MISSED", None: "(figure)"}[t["met"]]
        print(
            f"  issue {t['issue']}: {t['target']:70s} {met:8s} {t['measured']}"
            + (f"  [{t['note']}]" if t.get("note") else "")
        )


#: The figures :func:`make_figures` can write (the ones with data in the run).
FIGURE_NAMES = ("bench_error_cost.png", "bench_rates.png", "bench_cantilever.png")


def output_targets(out_dir, write_docs: bool) -> list:
    """``(option, md, figures folder, model_errors.json, bench.json or None, figures path
    in the page)`` for ``out_dir`` (a path, ``~`` already expanded, or None) and the source
    tree (``write_docs``)."""
    import pathlib

    targets = []
    if out_dir:
        d = pathlib.Path(out_dir)
        targets.append(
            ("--out", d / "benchmarks.md", d / "figures", d / "model_errors.json",
             d / "bench.json", "figures")
        )
    if write_docs:
        root = pathlib.Path(__file__).resolve().parents[1]
        targets.append(
            ("--write-docs", root / "docs" / "benchmarks.md", root / "docs" / "figures",
             root / "envs" / "data" / "model_errors.json", None, "figures")
        )
    return targets


def check_outputs(out_dir, write_docs: bool) -> None:
    """Before any measurement: every output path of :func:`write_outputs` is of the right
    kind (the files absent or files, the figure folders absent or writable folders), else a
    ``ValueError`` naming the option and the path (the command line prints one line)."""
    import os

    for opt, md, figs, table, raw, _ in output_targets(out_dir, write_docs):
        what = f"--out = {str(out_dir)!r}" if opt == "--out" else "--write-docs"

        def folder(p):
            if os.path.lexists(p) and not p.is_dir():
                raise ValueError(f"{what}: {str(p)!r} is a file; allowed: a folder there "
                                 "(or nothing: it is created)")
            if p.is_dir() and not os.access(p, os.W_OK | os.X_OK):
                raise ValueError(f"{what}: {str(p)!r} is not writable")

        def file(p):
            if p.is_dir():
                raise ValueError(f"{what}: {str(p)!r} is a folder; allowed: a file there "
                                 "(or nothing: it is written)")

        folder(figs)
        folder(table.parent)
        for f in (md, table, raw, *(figs / n for n in FIGURE_NAMES)):
            if f is not None:
                file(f)


def write_outputs(res: dict, out_dir, write_docs: bool) -> None:
    """``bench.json``, ``model_errors.json``, ``benchmarks.md`` and the figures into
    ``out_dir`` (a path with ``~`` already expanded: :func:`dynamics.cli_io.check_output_dir`'s
    result); with ``write_docs`` also into the source tree (docs/, envs/data/). All files are
    renamed into place together (:class:`dynamics.cli_io.OutputSet`): a failure leaves the
    paths as they were and no temporary file."""
    import os
    import tempfile

    from dynamics.cli_io import OutputSet
    from dynamics.jsonio import dumps

    targets = output_targets(out_dir, write_docs)
    # every file of every target renamed into place together: a failure leaves none
    with OutputSet() as outs:
        for _, md, figs, table, raw, rel in targets:
            outs.folder(figs)
            outs.folder(table.parent)
            tmp = outs.scratch(tempfile.mkdtemp(prefix=".bench_figures.", dir=figs))
            names = make_figures(res, tmp)
            for f in sorted(os.listdir(tmp)):
                outs.adopt(tmp / f, figs / f)
            from benchmarks.page import markdown

            outs.temp(md).write_text(markdown(res, {k: f"{rel}/{v}" for k, v in names.items()}))
            if "speed_error" in res:
                outs.temp(table).write_text(
                    dumps(model_error_rows(res["speed_error"]), indent=1) + "\n")
            if raw is not None:
                outs.temp(raw).write_text(dumps(res, default=json_default))


# ============================================================================ figures
_FAMILY_STYLE = {
    "quasistatic": {"marker": "s", "color": "tab:gray"},
    "modal default": {"marker": "o", "color": "tab:blue"},
    "modal fine": {"marker": "o", "color": "tab:cyan"},
    "modal substeps": {"marker": "^", "color": "tab:green"},
    "modal dt": {"marker": "v", "color": "tab:olive"},
    "reference": {"marker": "*", "color": "tab:red"},
    "solve_ivp": {"marker": "x", "color": "tab:purple"},
}


def _family(row, se_plan=None):
    from dynamics.model import DEFAULT_SETTINGS

    if row["model"] == "quasistatic":
        return "quasistatic"
    if row["model"] == "reference":
        return "reference"
    if row["model"] == "solve_ivp":
        return "solve_ivp"
    if row["dt"] != 0.05:
        return "modal dt"
    if row["newton_tol"] != DEFAULT_SETTINGS["newton_tol"]:
        return "modal fine"
    if row["substep_scale"] == DEFAULT_SETTINGS["substep_scale"]:
        return "modal default"
    return "modal substeps"


def figure_cost(row: dict, env_steps_005: float) -> float:
    """The error-cost figure's cost of a scene row: microseconds per 0.05 T0 of simulated
    time, whatever the row's ``dt`` (a ``dt = 0.1`` row takes half the steps of a
    ``dt = 0.05`` one). Our models: ``us_per_step * 0.05 / dt``; a ``solve_ivp`` row: its wall
    time over the scene's ``env_steps_005 = t_end / 0.05``."""
    if row["model"] in ("quasistatic", "modal"):
        return us_per_005_t0(row["us_per_step"], row["dt"])
    return row["wall_s"] * 1e6 / env_steps_005


def make_figures(res: dict, fig_dir) -> dict:
    """Small PNGs (matplotlib, Agg): error against cost per scene, the rates, the cantilever
    against PyElastica. Returns ``{key: file name}``."""
    import math

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    names = {}
    se = res.get("speed_error")
    peers = res.get("peers")
    if se:
        scenes = list(se["scenes"])
        ncol = 3
        nrow = math.ceil(len(scenes) / ncol)
        fig, axes = plt.subplots(nrow, ncol, figsize=(11, 3.3 * nrow), squeeze=False)
        ivp_rows = peers["solve_ivp"]["rows"] if peers else []
        for ax, name in zip(axes.flat, scenes):
            K = se["scenes"][name]["t_end"] / 0.05
            seen = set()
            for r in [x for x in se["rows"] if x["scene"] == name] + [
                x for x in ivp_rows if x["scene"] == name
            ]:
                e = r["errors"]["tip"]
                if e is None or r["over_budget"]:
                    continue
                fam = _family(r)
                st = _FAMILY_STYLE[fam]
                cost = figure_cost(r, K)
                ax.loglog(
                    cost,
                    max(e, 1e-9),
                    linestyle="none",
                    ms=5,
                    alpha=0.8,
                    label=fam if fam not in seen else None,
                    **st,
                )
                seen.add(fam)
                if fam == "modal default":
                    ax.annotate(
                        str(r["n_modes"]),
                        (cost, max(e, 1e-9)),
                        fontsize=6,
                        xytext=(2, 2),
                        textcoords="offset points",
                    )
            ax.set_title(name, fontsize=9)
            ax.set_xlabel("cost [us per 0.05 T0 simulated]", fontsize=8)
            ax.set_ylabel("max tip error [lbar]", fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(True, which="major", alpha=0.3)
        for ax in list(axes.flat)[len(scenes) :]:
            ax.axis("off")
        handles = {}
        for ax in axes.flat:
            for h, lab in zip(*ax.get_legend_handles_labels()):
                handles.setdefault(lab, h)
        fig.legend(
            handles.values(),
            handles.keys(),
            loc="lower right",
            fontsize=8,
            bbox_to_anchor=(0.98, 0.05),
        )
        fig.tight_layout()
        names["error_cost"] = "bench_error_cost.png"
        fig.savefig(fig_dir / names["error_cost"], dpi=80)
        plt.close(fig)
        # rates
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.2))
        for name, pts in se["summary"]["rate_modes"].items():
            pts = [(N, e) for N, e in pts if e]
            if pts:
                a1.semilogy(*zip(*pts), "o-", ms=4, label=name)
        a1.set_xlabel("N (modes)", fontsize=8)
        a1.set_ylabel("max tip error [lbar]", fontsize=8)
        a1.set_title("spatial error (reference substeps)", fontsize=9)
        for name, pts in se["summary"]["rate_order"].items():
            pts = [(s_, e) for s_, e in pts if e]
            if pts:
                a2.loglog(*zip(*pts), "o-", ms=4, label=name)
        if se["summary"]["rate_order"]:
            s_ = [0.05, 0.0125]
            a2.loglog(s_, [2e-5 * (x / 0.05) ** 2 for x in s_], "k--", lw=0.8, label="slope 2")
        a2.set_xlabel("substep scale sigma (h <= sigma L^2)", fontsize=8)
        a2.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        a2.set_title("time-stepping error, N = 4", fontsize=9)
        for a in (a1, a2):
            a.legend(fontsize=7)
            a.tick_params(labelsize=7)
            a.grid(True, alpha=0.3)
        fig.tight_layout()
        names["rates"] = "bench_rates.png"
        fig.savefig(fig_dir / names["rates"], dpi=80)
        plt.close(fig)
    if peers:
        c = peers["cantilever"]
        fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
        for ax, key, title in (
            (axes[0], "static", "static tip error [lbar]"),
            (axes[1], "frequency", "omega_1^2 relative error"),
        ):
            for route, st in (
                ("static solve", {"marker": "o", "color": "tab:blue"}),
                ("linearization", {"marker": "o", "color": "tab:blue"}),
                ("damped dynamics", {"marker": "^", "color": "tab:green"}),
                ("free vibration", {"marker": "^", "color": "tab:green"}),
            ):
                pts = [
                    (r["wall_s"], max(r["error"], 1e-16))
                    for r in c[key]
                    if r["tool"] == "ours" and r["route"] == route
                ]
                if pts:
                    ax.loglog(*zip(*pts), linestyle="none", ms=5, label=f"ours: {route}", **st)
            pts = [(r["wall_s"], r["error"]) for r in c[key] if r["tool"] == "pyelastica"]
            if pts:
                ax.loglog(*zip(*pts), "s", color="tab:red", ms=5, label="PyElastica")
            ax.set_xlabel("wall time [s]", fontsize=8)
            ax.set_title(title, fontsize=9)
            ax.legend(fontsize=7)
            ax.tick_params(labelsize=7)
            ax.grid(True, alpha=0.3)
        fig.tight_layout()
        names["cantilever"] = "bench_cantilever.png"
        fig.savefig(fig_dir / names["cantilever"], dpi=80)
        plt.close(fig)
    return names


# ============================================================================ the document
#: Threading figures measured by hand under another condition than the run's (the run that
