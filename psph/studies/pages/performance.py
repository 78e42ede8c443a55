"""``docs/performance.md`` from the CSVs the benchmarks append to (``python -m
psph.studies.pages`` writes it).

Reads ``docs/results/``: ``bench_operator.csv`` (``benchmarks/bench_operator.py``),
``bench_pulse.csv`` (``benchmarks/bench_pulse.py``), ``bench_laser.csv``
(``benchmarks/bench_laser.py``), ``memory_model.csv`` (``benchmarks/memory_model.py``),
``bench_scaling.csv`` (``benchmarks/bench_scaling.py``), ``weak_scaling.csv``
(``benchmarks/weak_scaling.py``) and ``scheme_runtimes.csv`` (``benchmarks/bench_schemes.py``). Every
table shows the latest measurement of each configuration, with the date and the CPU it
was taken on; no figure on the page is typed by hand.
"""

from __future__ import annotations

from psph.numerics import memory
from psph.studies.results import RESULTS, read_csv
from psph.studies.scaling import strong_table, weak_table

PAGE = "docs/performance.md"


def latest(name, *key):
    """The last row of each ``key`` in ``docs/results/<name>`` (in file order)."""
    path = RESULTS / name
    if not path.exists():
        return []
    rows = {}
    for row in read_csv(path):
        rows[tuple(row.get(k) for k in key)] = row
    return list(rows.values())


def when(rows) -> str:
    dates = sorted({r["date"] for r in rows if r.get("date")})
    cpus = sorted({r["cpu"] for r in rows if r.get("cpu")})
    if not dates:
        return "(not measured yet)"
    span = dates[0] if len(dates) == 1 else f"{dates[0]} to {dates[-1]}"
    return f"measured {span} on {', '.join(cpus)}"


def missing(command) -> list[str]:
    return [f"Not measured yet: run `{command}`.", ""]


def operator_section():
    rows = sorted(latest("bench_operator.csv", "ranks"), key=lambda r: r["ranks"])
    out = ["## One Laplacian application (`benchmarks/bench_operator.py`)", ""]
    if not rows:
        return out + missing("mpirun -n 2 .venv/bin/python benchmarks/bench_operator.py")
    r0 = rows[0]
    out += [
        f"FMFS weights, Wendland quintic, h = {r0['h_over_dx']} dx, on the 203k lattice (41 x "
        f"81 x 61, the seed's sheet at dx = 2.5 um): {r0['nnz']:,} nonzeros, "
        f"{r0['nnz_per_row']} per row ({when(rows)}). Bytes per application: 12 per nonzero "
        "(float64 value, 32-bit column), 16 per row (pointer, result), 8 per local particle "
        "(the field); the triad counts 24 bytes per element, as STREAM does (the hardware "
        "also reads the target for write-allocate, so its true traffic is higher, which is "
        "why the ratio can exceed 1). Then again with template rows, as the laser case runs "
        "it (below).", "",
        "| ranks | one application | G nonzeros/s | effective GB/s | triad GB/s | ratio | "
        "with template rows | template rows | halo exchange | neighbour lists | FMFS weights |",
        "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['ranks']} | {r['apply_ms']:.2f} ms | {r['gnnz_per_s']:.3f} | "
                   f"{r['effective_gbs']:.2f} | {r['triad_gbs']:.2f} | {r['ratio']:.2f} | "
                   f"{r['template_ms']:.2f} ms ({r['template_speedup']:.2f}x) | "
                   f"{r['template_rows']:,} | {r['halo_ms']:.3f} ms | {r['neighbors_s']:.2f} s | "
                   f"{r['weights_s']:.2f} s |")
    out += ["", "```bash", ".venv/bin/python benchmarks/bench_operator.py",
            "mpirun -n 2 .venv/bin/python benchmarks/bench_operator.py", "```", "",
            "What makes the product fast: the weights are assembled once (the seed re-evaluates "
            "its sums every step); the column indices are read as unsigned 32-bit integers, which "
            "spares every load Numba's negative-index wrap-around; four partial sums per row "
            "break the floating-point add chain, in an order fixed by the global ids so that "
            "results do not depend on the rank count; the particles stay in lattice order, a "
            "spatial order.", ""]
    return out


def pulse_section():
    rows = latest("bench_pulse.csv", "ranks", "extra")
    out = ["## The whole Gaussian-pulse benchmark (`benchmarks/bench_pulse.py`)", ""]
    if not rows:
        return out + missing(".venv/bin/python benchmarks/bench_pulse.py --ranks 2 --repeats 5")
    out += [f"The pulse at dx = 0.25, jittered, RK4 ({when(rows)}; medians):", "",
            "| run | particles | steps | end to end (`mpirun` start to exit) | set-up | of which "
            "the stable step | time loop | L2 error |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        label = f"{r['scheme']}, {r['kernel']}, h = {r['h_over_dx']} dx, {r['ranks']} ranks"
        out.append(f"| {label}{' ' + r['extra'] if r['extra'] else ''} | {r['particles']:,} | "
                   f"{r['steps']} | "
                   f"{r['wall_median']:.2f} s ({r['wall_min']:.2f} to {r['wall_max']:.2f}, "
                   f"{r['repeats']} runs) | {r['setup_median']:.2f} s | "
                   f"{r['stability_median']:.2f} s | {r['loop_median']:.3f} s | "
                   f"{r['L2']:.3e} |")
    out += ["", "```bash", ".venv/bin/python benchmarks/bench_pulse.py --ranks 2 --repeats 5", "```",
            "", "`docs/gaussian-pulse.md` has the wall time of every point of the 216-run "
            "sweep; `docs/accuracy-vs-cost.md` puts every scheme, kernel, h, dx, arrangement "
            "and integrator on error-against-cost plots.", ""]
    return out


def laser_section():
    rows = {r["run"]: r for r in latest("bench_laser.csv", "run", "ranks")}
    out = ["## The laser case at 27k, 203k, 672k and 1.6M particles (`benchmarks/bench_laser.py`)", ""]
    if not rows:
        return out + missing(".venv/bin/python benchmarks/bench_laser.py")
    runs = [r for r in rows.values() if r.get("loop") is not None]
    out += [f"Whole `mpirun -n 2 .venv/bin/python -m psph SCENE --out DIR` commands, all four "
            f"effects, 150 us, warm JIT cache ({when(list(rows.values()))}). The times inside "
            "are the run summary's (the slowest rank's); halo and collectives are the "
            "communicator's own timers; the memory is every rank's peak resident set "
            "(`getrusage`, 10^9 bytes), summed over the ranks.", "",
            "| run | particles | steps | whole command | set-up | loop | conduction | removal | "
            "refresh | halo + collectives | peak memory (all ranks) | a particle | output |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in runs:
        per = r["peak_gb_total"] * 1e9 / r["particles"]
        repeats = f", median of {r['repeats']}" if r["repeats"] > 1 else ""
        out.append(f"| {r['run']} | {r['particles']:,} | {r['steps']} | {r['wall']:.2f} s"
                   f"{repeats} | {r['setup']:.2f} s | {r['loop']:.2f} s | {r['conduction']:.2f} s "
                   f"| {r['removal']:.2f} s | {r['refresh']:.2f} s | "
                   f"{r['halo'] + r['reductions']:.2f} s | {r['peak_gb_total']:.2f} GB | "
                   f"{per / 1e3:.2f} kB | {r['output_mb']:.0f} MB, {r['snapshots']} snapshots |")
    check = rows.get("1.6M set-up (--check)")
    out += [""]
    if check:
        out += [f"The 1.6M set-up alone (`mpirun -n 2 .venv/bin/python -m psph laser_1600k "
                f"--check`: lattice, neighbours, weights, the stable step, the effects): "
                f"{check['wall']:.1f} s as a whole command.", ""]
    for r in runs:
        out.append(f"- {r['run']}: removed volume {r['removed_volume_pct']:.2f}% of the beam "
                   f"cylinder, depth {r['penetration_depth_um']:.2f} um; chi {r['chi']} "
                   f"(stable up to {r['chi_stable']:.3g}); {r['template_rows']:,} template "
                   f"rows.")
    out += ["", "```bash", ".venv/bin/python benchmarks/bench_laser.py      # all five runs",
            ".venv/bin/python benchmarks/bench_laser.py --quick  # 27k and 203k once", "```", "",
            "Conduction (the product with template rows, and its halo) is most of the loop; "
            "removal (the candidate scan around the molten particles and the in-place rebuild of "
            "their neighbours' rows) is the largest of the rest; the refresh of the laser's "
            "absorbers (column tops, void normals) and of the loss lists is kept from the "
            "particles whose labels changed (`psph.physics.absorbers.ColumnTops`, `SurfaceList`), so it "
            "costs in proportion to them, not to the particles.", ""]
    return out


def memory_section():
    rows = latest("memory_model.csv", "scene", "h_over_dx", "ranks")
    out = ["## Memory, and the estimate that refuses what cannot fit (`benchmarks/memory_model.py`)",
           ""]
    if not rows:
        return out + missing(".venv/bin/python benchmarks/memory_model.py")
    out += [f"Before it allocates, the set-up estimates the peak memory of the busiest rank "
            f"(`psph/numerics/memory.py`): {memory.PROCESS_BASE / 1e9:.2f} GB a process, plus "
            f"{memory.PER_PARTICLE:.0f} B a particle and {memory.PER_NEIGHBOUR:.0f} B a "
            "neighbour of each of its particles, owned and ghost, where the bulk rows are "
            f"template rows that store no weights ({memory.PER_NEIGHBOUR_STORED:.0f} B where "
            "every row keeps its weights); it refuses a scene whose ranks "
            "on one node would need more than the node has (`parallel.check_memory = false` "
            f"skips it). Each row is a fresh three-step run, every rank's peak from the run "
            f"summary ({when(rows)}):", "",
            "| scene | h/dx | ranks | particles of the busiest rank (owned + ghost) | "
            "neighbours | peak (busiest rank) | estimate | estimate / peak |",
            "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['scene']} | {r['h_over_dx']} | {r['ranks']} | "
                   f"{r['n_local_busiest']:,} | {r['neighbours']:.0f} | "
                   f"{r['peak_gb_busiest']:.3f} GB | {r['estimate_gb']:.3f} GB | "
                   f"{r['ratio']:.2f} |")
    ratios = [r["ratio"] for r in rows]
    out += ["", f"The estimate lies {min(ratios):.2f} to {max(ratios):.2f} times above the "
            "measured peaks: it errs on the large side, so that it refuses only scenes that "
            "cannot fit.", ""]
    return out


def memory_profile_section():
    stages = latest("memory_profile.csv", "rank", "stage")
    arrays = latest("memory_arrays.csv", "owner", "array")
    out = ["## Where the memory goes (`benchmarks/memory_profile.py`)", ""]
    if not stages:
        return out + missing("mpirun -n 2 .venv/bin/python benchmarks/memory_profile.py")
    scene, particles = stages[0]["scene"], stages[0]["particles"]
    ranks = sorted({r["rank"] for r in stages})
    peak = sum(max(r["peak_gb"] for r in stages if r["rank"] == k) for k in ranks)
    out += [f"`{scene}`, {particles:,} particles on {len(ranks)} ranks ({when(stages)}): "
            f"peak resident set {peak:.2f} GB over all ranks, {peak * 1e9 / particles:.0f} B "
            "a particle, the Python processes included. Resident set of rank 0 at the end "
            "of each stage, and the largest since the previous one:", "",
            "| stage | time (s) | resident (GB) | peak in the stage (GB) |", "|---|---|---|---|"]
    for r in (r for r in stages if r["rank"] == ranks[0]):
        out.append(f"| {r['stage']} | {r['seconds']:.2f} | {r['rss_gb']:.3f} | "
                   f"{r['peak_gb']:.3f} |")
    out += ["", "The arrays the run keeps after its set-up (all ranks, per particle; those of "
            "at least 0.5 B):", "", "| owner | array | B a particle | MB on rank 0 |",
            "|---|---|---|---|"]
    for r in arrays:
        out.append(f"| {r['owner']} | `{r['array']}` | {r['bytes_per_particle']:.1f} | "
                   f"{r['mb_rank0']:.1f} |")
    per = {r["array"]: r["bytes_per_particle"] for r in arrays if r["owner"] == "operator"}
    if "val" in per and "col" in per:
        share = (per["val"] + per["col"]) * particles / (peak * 1e9)
        stored = per["val"] / (2.0 * per["col"])  # 8 B a weight against 4 B a column
        out += ["", f"The operator's columns (`col`, 4 B a neighbour) and weights (`val`) are "
                f"{share:.0%} of the peak. Only the rows that are not template rows store "
                f"weights, 8 B a neighbour ({stored:.0%} of the slots, with the room the "
                "assembly left); the template rows, the bulk, read theirs from the template "
                "row, and the set-up assembles only the rows whose geometry differs from the "
                "template row's, plus a sample of the others that must match it "
                "(`psph/numerics/template_rows.py`)."]
    return out + [""]


def scaling_section():
    rows = sorted(latest("bench_scaling.csv", "scene", "ranks", "extra"),
                  key=lambda r: (r["scene"], r["extra"] or "", r["ranks"]))
    out = ["## Strong scaling of 203k (`benchmarks/bench_scaling.py`)", ""]
    if not rows:
        return out + missing(".venv/bin/python benchmarks/bench_scaling.py --ranks 1 2 3 4 --repeats 3")
    out += [f"Medians of {rows[0]['repeats']} runs ({when(rows)}; ranks beyond the "
            f"{rows[0]['cores']} cores are oversubscribed):", "",
            "| scene | ranks | set-up (s) | loop (s) | loop speedup | conduction (s) | "
            "removal (s) | refresh (s) | halo + collectives (s) |",
            "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        note = " (oversubscribed)" if r["ranks"] > r["cores"] else ""
        out.append(f"| {r['scene']} {r['extra'] or ''} | {r['ranks']}{note} | {r['setup']:.2f} | "
                   f"{r['loop']:.2f} | {r['speedup']:.2f} | {r['conduction']:.2f} | "
                   f"{r['removal']:.2f} | {r['refresh']:.2f} | "
                   f"{r['halo'] + r['reductions']:.2f} |")
    out += ["", "```bash", ".venv/bin/python benchmarks/bench_scaling.py --ranks 1 2 3 4 --repeats 3",
            "```", ""]
    return out + template_paragraph()


def template_paragraph():
    """What the template rows do, and whether they paid on the CPUs measured."""
    rows = sorted(latest("bench_operator.csv", "cpu", "ranks"), key=lambda r: (r["cpu"], r["ranks"]))
    text = ("**Template rows** (`numerics.template`, on by default): the bulk rows all carry "
            "the centre row's weights, to 1e-12, and the product reads them from that one row, "
            "which stays in cache, streaming 4 bytes a nonzero instead of 12; on the box's "
            "lattice most of them are stencil rows, swept along the local index at fixed "
            "offsets without even their columns (`psph/numerics/stencil_rows.py`). They store no "
            "weights of their own. A rebuilt or re-coupled row leaves the template (and gets "
            "storage); a test checks that the template changes no label and no "
            "temperature by more than 1e-11 over a whole 27k run (`tests/test_sheet.py`). "
            "Whether it pays depends on the CPU: ")
    parts = [f"{r['template_speedup']:.2f} times as fast on {r['ranks']} rank(s) of the "
             f"{r['cpu']} ({r['date']}), where the plain product reaches {r['ratio']:.2f} of "
             f"the triad bandwidth" for r in rows]
    verdict = ("fewer bytes help a product that is limited by memory traffic; one that falls "
               "well short of the bandwidth is limited by its instruction stream, and there the "
               "template's second loop costs a little")
    return [text + "; ".join(parts) + f" (`benchmarks/bench_operator.py`). {verdict[0].upper()}"
            f"{verdict[1:]}.", ""]


def weak_section():
    rows = latest("weak_scaling.csv", "scene")
    out = ["## Weak scaling, and where slabs stop scaling (a model from measured costs)", ""]
    if not rows:
        return out + missing("mpirun -n 2 .venv/bin/python benchmarks/weak_scaling.py")
    k = rows[-1]
    out += [f"`mpirun -n 2 .venv/bin/python benchmarks/weak_scaling.py` measures ({when([k])}), with "
            f"both cores busy: the work spread over the whole sheet, c = {k['c_ns']:.1f} ns a "
            f"particle and step; the work done only around the beam (removal, the refresh of "
            f"the effects' lists, the laser), w = {k['w_ms']:.2f} ms a step at 203k, in a zone "
            f"{k['zone_um']:.0f} um wide of the sheet's {k['length_um']:.0f} um along the slab "
            f"axis; the halo exchange, alpha = {k['alpha_us']:.1f} us + "
            f"{k['beta_gbs']:.2f} GB/s; and the step's small collective, "
            f"{k['collective_us']:.1f} us. One step of the busiest of P ranks then takes", "",
            "    T(P) = c N / P + w s(P) + 2 (alpha + 9 g A / bandwidth) + 2 t_coll log2 P", "",
            "with A the particles of a slab-axis plane, g = ceil(2h/dx) ghost planes, 9 bytes a "
            "ghost (field and label) and s(P) the largest part of the beam's zone one slab "
            "holds. Strong scaling it predicts (the beam's work scaled with the particle count):",
            "", "| scene | ranks | spread work (ms) | beam work, busiest rank (ms) | halo + "
            "collectives (ms) | speedup | efficiency |", "|---|---|---|---|---|---|---|"]
    strong = strong_table(k)
    for r in strong:
        if r["ranks"] > 1:
            out.append(f"| {r['scene']} | {r['ranks']} | {r['spread_ms']:.2f} | "
                       f"{r['beam_ms']:.2f} | {r['halo_ms']:.3f} | {r['speedup']:.1f} | "
                       f"{r['efficiency']:.2f} |")
    limits = {r["scene"]: r["max_ranks"] for r in strong}
    out += ["", "Slabs run out at ny / g ranks (a slab must be at least as thick as the ghost "
            "layer): " + ", ".join(f"{v} for {s}" for s, v in limits.items()) + ". The halo is "
            "not what stops slabs (it is a few planes whatever the rank count); the beam is: "
            "past a few ranks, the slabs that hold the zone around the hole do all the removal "
            "and refresh work while the others wait.", "",
            "Weak scaling of the work spread over the sheet, 100,000 particles a rank:", "",
            "| ranks | sheet grows along the slab axis: halo share | efficiency | grows in all "
            "three directions: halo share | efficiency | slab thickness (planes) |",
            "|---|---|---|---|---|---|"]
    for r in weak_table(k):
        if r["ranks"] > 1:
            flag = "" if r["thickness"] >= r["ghost_planes"] else ", thinner than the ghost layer"
            out.append(f"| {r['ranks']} | {r['along_share']:.3f} | {r['along_efficiency']:.2f} | "
                       f"{r['iso_share']:.3f} | {r['iso_efficiency']:.2f} | "
                       f"{r['thickness']:.1f}{flag} |")
    out += ["", "Grown along the slab axis, slabs weak-scale almost perfectly; grown in all "
            "three directions the cross-section, and with it the halo, grows as P^(2/3) while "
            "the slabs thin as P^(-2/3), and a 2D or 3D decomposition is needed. Between nodes, "
            "pass the network's latency and bandwidth (`--alpha-us`, `--beta-gbs`).", ""]
    return out


def schemes_section():
    rows = latest("scheme_runtimes.csv", "resolution", "scheme")
    out = ["## The six schemes at 27k, 203k and 1.6M (like seed figure 9; "
           "`benchmarks/bench_schemes.py`)", ""]
    if not rows:
        return out + missing(".venv/bin/python benchmarks/bench_schemes.py")
    resolutions = list(dict.fromkeys(r["resolution"] for r in rows))
    schemes = list(dict.fromkeys(r["scheme"] for r in rows))
    by = {(r["resolution"], r["scheme"]): r for r in rows}
    out += [f"Every scheme inside, PSE on the surfaces, Wendland, h = 1.25 dx at all three "
            f"resolutions, all effects, 150 us, {rows[0]['ranks']} ranks, the whole `mpirun ... "
            f"python -m psph` command ({when(rows)}). The seed's runtimes are from its tables 4 "
            "and 6 (serial, Wendland, h = 1.25 dx); its 1.6M runtimes are drawn in its figure 9 "
            "but not printed.", "",
            "| scheme | " + " | ".join(f"{res} psph: wall (set-up + loop) | {res} seed"
                                       for res in resolutions) + " |",
            "|---" * (1 + 2 * len(resolutions)) + "|"]
    for s in schemes:
        cells = []
        for res in resolutions:
            r = by.get((res, s))
            cells.append(f"{r['wall']:.1f} s ({r['setup']:.1f} + {r['loop']:.1f})" if r else "")
            cells.append(f"{r['seed_runtime']} s" if r and r["seed_runtime"] is not None else "-")
        out.append(f"| {s} | " + " | ".join(cells) + " |")
    out += ["", "![scheme runtimes](figures/scheme_runtimes.png)", "",
            "The schemes differ only in the set-up: psph assembles the weights once, and the "
            "loop then costs the same for every scheme, one product over the same nonzeros. The "
            "seed's runtime, which re-evaluates its sums every step, is ordered by the scheme's "
            "cost.", ""]
    return out


def conduction_section():
    rows = latest("bench_conduction.csv", "scene", "ranks")
    out = ["## Conduction against the memory traffic (`benchmarks/bench_conduction.py`)", ""]
    if not rows:
        return out + missing("mpirun -n 2 .venv/bin/python benchmarks/bench_conduction.py")
    out += [f"The conduction of one step (the halo exchange and one operator product, as the "
            f"scene runs it: template rows, stencil rows, the pair coupling) against the least "
            f"traffic it needs (nothing a nonzero of a stencil row, which is swept at fixed "
            f"index offsets, 4 bytes a nonzero of another template row, 12 any other; 8 bytes a "
            f"row and 25 more a row that is not a stencil row; 8 a local particle, 16 a ghost) "
            f"at the triad bandwidth of the same run, all ranks at once ({when(rows)}). The bar "
            f"(issue 13) is a ratio of at most 1.5 at 1.6M.", "",
            "| scene | ranks | particles | nonzeros | in template rows | swept | least traffic | "
            "conduction | triad | bound | ratio | in cache |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        floor = r.get("floor_ms")
        floor = f"{floor:.1f} ms" if floor not in (None, "") else "not measured"
        out.append(f"| {r['scene']} | {r['ranks']} | {r['particles']:,} | {r['nnz']:,} | "
                   f"{r['template_nnz'] / r['nnz']:.0%} | {r['stencil_nnz'] / r['nnz']:.0%} | "
                   f"{r['traffic_mb']:.0f} MB | "
                   f"{r['conduction_ms']:.1f} ms | {r['triad_gbs']:.2f} GB/s | "
                   f"{r['bound_ms']:.1f} ms | {r['ratio']:.2f} | {floor} |")
    big = [r for r in rows if r["scene"] == "laser_1600k" and r.get("floor_ms") not in (None, "")]
    if big:
        r = big[-1]
        out += ["", f"*In cache* is the same product with no wait for memory: its kernels timed "
                f"over windows of rows that stay in each core's L2 cache, called again and again, "
                f"per row (the sweep) and per nonzero (the other rows), over every row. At 1.6M "
                f"the sweep of the stencil rows (`psph/numerics/stencil_rows.py`) takes "
                f"{r['sweep_ms']:.1f} ms, and {r['floor_sweep_ms']:.1f} ms in cache: it is "
                f"limited by its instructions (three operations a nonzero, vectorised across "
                f"rows, the CSR product's order kept so that it gives the same bits), and moves "
                f"almost no bytes. The other rows, by their columns, take {r['rows_ms']:.1f} ms, "
                f"{r['floor_rows_ms']:.1f} ms of it in cache. The whole conduction takes "
                f"{r['conduction_ms'] / r['floor_ms']:.2f} times its in-cache time, while the "
                f"traffic bound is {r['bound_ms'] / r['floor_ms']:.2f} times it: on these two "
                f"cores, which share the socket's memory bandwidth, the product is limited by "
                f"its instructions, not by its memory traffic. With every byte in cache it "
                f"would still take {r['floor_ms'] / r['bound_ms']:.1f} times the bound, so no "
                f"change to its memory traffic can bring the ratio to the bar's 1.5 (not met); "
                f"every byte the sweep spares lowers the bound, not the time. Without the sweep the least traffic of the same rows (every "
                f"template row's columns read, as before the stencil rows) would allow "
                f"{r['csr_bound_ms']:.1f} ms at this bandwidth: the conduction takes "
                f"{r['conduction_ms'] / r['csr_bound_ms']:.2f} times that."]
    return out + ["", "`mpirun -n 2 .venv/bin/python benchmarks/bench_conduction.py "
                  "--scene laser_1600k`", ""]


def scale_section():
    rows = latest("scale_runs.csv", "scene", "ranks", "steps")
    out = ["## The largest runs (`benchmarks/record_run.py`)", ""]
    if not rows:
        return out + missing("benchmarks/record_run.py OUT_DIR --scene NAME")
    out += [f"Whole runs on this machine, from their run summaries ({when(rows)}): the peak "
            "is every rank's peak resident set (Python processes included) summed; the step "
            "time is the loop over the steps (of the last job, for a run continued with "
            "`--restart`), and the median step the median of the steps' own wall times, "
            "which a pause or a loaded machine moves less.", "",
            "| scene | ranks | particles | steps | set-up | time a step | median step | "
            "conduction a step | peak (per rank) | bytes a particle |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        median = r.get("step_median_s")
        out.append(f"| {r['scene']} | {r['ranks']} | {r['particles']:,} | {r['steps']} | "
                   f"{r['setup_s']:.1f} s | {r['step_s']:.3f} s | "
                   f"{f'{median:.3f} s' if isinstance(median, float) else '-'} | "
                   f"{r['conduction_step_s']:.3f} s "
                   f"| {r['peak_gb']:.2f} GB ({r['peak_gb_per_rank']:.2f}) | "
                   f"{r['bytes_per_particle']:,} |")
    return out + ["", "The commands are in `benchmarks/record_run.py`'s docstring.", ""]


def page() -> str:
    lines = ["# Performance", "",
             "Generated by `python -m psph.studies.pages` from the CSVs under "
             "`docs/results/` that the benchmarks append to (do not edit by hand). Every table "
             "says when and on which CPU it was measured; the machine is shared and noisy, so "
             "the figures are medians where a benchmark repeats, and each ratio is taken within "
             "one run. Run the commands after `source run/env.sh` (one Numba thread per rank, "
             "warm JIT cache).", ""]
    for section in (operator_section, pulse_section, laser_section, memory_section,
                    memory_profile_section, conduction_section, scale_section,
                    scaling_section, weak_section, schemes_section):
        lines += section()
    return "\n".join(lines).rstrip() + "\n"
