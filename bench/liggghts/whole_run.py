#!/usr/bin/env python3
"""Per-phase timing of whole runs (fill, settle, discharge) of one case in Granary and LIGGGHTS.

usage: whole_run.py --liggghts LOG [--liggghts-run DIR] --granary RUN.json [--granary RUN.json ...]
                    [--json OUT.json]

--liggghts      log.liggghts of a make_deck.py `full` deck (one `run` per chunk of 1000 steps)
--liggghts-run  its run directory: discharge.dat (flow rate) and cpu.trace (cpu_trace.py of the
                invocation, watching the log: CPU seconds per phase, the whole process's wall
                and CPU seconds); default: the log's folder. A Granary run's cpu.trace is looked
                for beside its RUN.json
--granary       output of bench/run_case (its "phases"); several: runs of the same case at
                different times (before and after LIGGGHTS, against the machine's drift),
                the table shows their median per phase and every run's wall seconds
--json          also write the parsed phases of every run as JSON

Phases, as Granary's run names them:
  fill       insertion, until the last particle is placed. LIGGGHTS: the `run` chunks up to the
             one in which its insertion fix placed its last particles ("INFO: Particle insertion
             ... at step S"); the deck's chunks are 1000 steps, Granary's fill chunks an
             insertion period (200 steps), so LIGGGHTS's fill may count up to 999 steps more
             (fewer steps of settle): compare their particle-steps/s, or fill + settle
  settle     until the bed is at rest (the same kinetic-energy criterion every 1000 steps).
             LIGGGHTS: the chunks after the fill up to the deck's GRANARY_SETTLED print
  discharge  from the stopper's removal to the end (empty, jammed or the time limit)
wall_s: LIGGGHTS the sum of its `run`s' "Loop time" (set-up of each `run` excluded), Granary the
wall time between progress reports; cpu_s: LIGGGHTS from its cpu.trace (to within a 0.05 s
sample at each phase's end; the fill carries the start-up), Granary its own process CPU clock
between reports. `whole proc.` is the whole invocation (reading the meshes, set-up, output).
On a shared machine the CPU seconds are the steadier figure: L_c/w, LIGGGHTS's CPU over wall
seconds, and Granary's cpu_s against wall_s show how much of a core each run got. particle-steps: per chunk, the steps
times the mean of the particle counts in the system at its start and end (the grains falling
below the outlet until they are removed included), the same definition in both codes.
G/L: Granary's particle-steps/s over LIGGGHTS's (G/Lcpu: per CPU second); for the whole
process, LIGGGHTS's seconds over Granary's (the same case, so the same work). Flow rates: analyze.py's 20-80 % fit of
each code's discharged mass series.
"""
import json
import os
import re
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import analyze  # noqa: E402  (the flow-rate fit both comparisons use)

PHASES = ("fill", "settle", "discharge")

_LOOP = re.compile(r"^Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
_INSERTED = re.compile(r"^INFO: Particle insertion \S+: inserted (\d+) particle templates .* at step (\d+)")
_HEADER = re.compile(r"^\s*Step\s+Atoms\b")


class ParseError(ValueError):
    pass


def parse_liggghts_log(text):
    """The `run` chunks of a make_deck.py full-mode log, each assigned to its phase.

    Returns {"chunks": [{"phase", "start_step", "steps", "loop_s", "atoms_start", "atoms_end"}],
    "last_insertion_step"}. Raises ParseError when the log is not a complete full-mode run."""
    chunks, header_rows, in_thermo = [], [], False
    last_insert, settled_at = None, None   # settled_at: chunks done when GRANARY_SETTLED printed
    end_byte = 0
    for line in text.splitlines(keepends=True):
        end_byte += len(line.encode())
        m = _LOOP.match(line)
        if m:
            if not header_rows:
                raise ParseError("a Loop time line without the thermo rows of its run: %r" % line)
            steps = int(m.group(3))
            start, atoms_start = header_rows[0]
            chunks.append({"start_step": start, "steps": steps, "loop_s": float(m.group(1)),
                           "atoms_start": atoms_start, "atoms_end": int(m.group(4)), "log_end_byte": end_byte})
            header_rows, in_thermo = [], False
            continue
        if _HEADER.match(line):
            header_rows, in_thermo = [], True
            continue
        if in_thermo:
            f = line.split()
            if len(f) >= 2 and f[0].isdigit() and f[1].isdigit():
                header_rows.append((int(f[0]), int(f[1])))
                continue
            in_thermo = False
        m = _INSERTED.match(line)
        if m and settled_at is None and int(m.group(1)) > 0:
            last_insert = int(m.group(2))
        if line.startswith("GRANARY_SETTLED") and settled_at is None:
            settled_at = len(chunks)
    if not chunks:
        raise ParseError("no `run` with a Loop time in the log")
    if last_insert is None:
        raise ParseError("no particle insertion in the log (not a full-mode deck?)")
    if settled_at is None:
        raise ParseError("no GRANARY_SETTLED line: the fill or the settle did not finish")
    if settled_at == len(chunks):
        raise ParseError("no discharge `run` after GRANARY_SETTLED: the run did not finish")
    for k, c in enumerate(chunks):
        if k >= settled_at:
            c["phase"] = "discharge"
        elif c["start_step"] < last_insert or k == 0:
            c["phase"] = "fill"
        else:
            c["phase"] = "settle"
    return {"chunks": chunks, "last_insertion_step": last_insert}


def parse_trace(text):
    """cpu_trace.py's samples [(wall_s, cpu_s, bytes)] and its end (wall_s, cpu_s) or None."""
    samples, end = [], None
    for line in text.splitlines():
        f = line.split()
        if f[:2] == ["#", "end"] and len(f) >= 4:
            end = (float(f[2]), float(f[3]))
        elif len(f) == 3 and not line.startswith("#"):
            samples.append((float(f[0]), float(f[1]), int(f[2])))
    return samples, end


def cpu_when_written(samples, byte):
    """CPU seconds at the first sample whose watched size covers `byte` (None: never seen)."""
    for _, cpu, size in samples:
        if size >= byte:
            return cpu
    return None


def liggghts_phases(chunks, trace=None):
    """Per phase: wall_s (sum of Loop times), steps, particle_steps and, with cpu_trace.py's
    samples of the log, cpu_s (from the process start to the end of the phase's last chunk,
    less the earlier phases: the first phase carries LIGGGHTS's start-up)."""
    out = {p: {"wall_s": 0.0, "steps": 0, "particle_steps": 0.0, "cpu_s": float("nan")} for p in PHASES}
    for c in chunks:
        t = out[c["phase"]]
        t["wall_s"] += c["loop_s"]
        t["steps"] += c["steps"]
        t["particle_steps"] += c["steps"] * 0.5 * (c["atoms_start"] + c["atoms_end"])
    if trace:
        before = 0.0
        for p in PHASES:
            last = [c for c in chunks if c["phase"] == p][-1:]
            cpu = cpu_when_written(trace, last[0]["log_end_byte"]) if last else None
            if cpu is None:
                break
            out[p]["cpu_s"], before = cpu - before, cpu
    return out


def granary_phases(run):
    """Phases of a run_case result (its "phases" list), keyed by phase name."""
    if "phases" not in run:
        raise ParseError("no \"phases\" in the run_case output (a run_case built before it reported them?)")
    out = {p: {"wall_s": 0.0, "steps": 0, "particle_steps": 0.0, "cpu_s": 0.0} for p in PHASES}
    for p in run["phases"]:
        if p["phase"] not in out:
            if p["steps"] == 0:
                continue   # the final report ("done") after the last chunk
            raise ParseError("unknown phase %r with %d steps" % (p["phase"], p["steps"]))
        t = out[p["phase"]]
        t["wall_s"] += p["wall_seconds"]
        t["cpu_s"] += p["cpu_seconds"]
        t["steps"] += int(p["steps"])
        t["particle_steps"] += p["particle_steps"]
    return out


def with_totals(phases):
    """Adds "fill+settle" and "total" (the sums) to a phases dict."""
    out = dict(phases)
    for name, parts in (("fill+settle", ("fill", "settle")), ("total", PHASES)):
        out[name] = {k: sum(phases[p][k] for p in parts) for k in phases["fill"]}
    return out


def ratio(num, den):
    return num / den if den == den and den > 0 and num == num else float("nan")


def read(path):
    with open(path) as fh:
        return fh.read()


def process_of(trace_path):
    """(wall_s, cpu_s) of a whole invocation from its cpu_trace.py file; NaNs without one."""
    try:
        _, end = parse_trace(read(trace_path))
    except OSError:
        end = None
    return end or (float("nan"), float("nan"))


def report(L, G_runs, lig_process, g_process, lig_flow, g_flows, out=sys.stdout):
    """The side-by-side table; returns its rows (phase -> figures) for --json."""
    med = lambda name, key: statistics.median(g[name][key] for g in G_runs)
    print("%-12s %8s %8s %9s %9s %9s %9s %8s %8s %6s %6s %6s  %s" % (
        "phase", "G_steps", "L_steps", "G_wall_s", "L_wall_s", "G_cpu_s", "L_cpu_s", "G_p-st/s", "L_p-st/s",
        "G/L", "G/Lcpu", "L_c/w", "Granary wall_s of each run"), file=out)
    rows = {}
    for name in PHASES + ("fill+settle", "total"):
        g = {k: med(name, k) for k in ("wall_s", "cpu_s", "steps", "particle_steps")}
        l = L[name]
        g_rate, l_rate = ratio(g["particle_steps"], g["wall_s"]), ratio(l["particle_steps"], l["wall_s"])
        g_cpu_rate, l_cpu_rate = ratio(g["particle_steps"], g["cpu_s"]), ratio(l["particle_steps"], l["cpu_s"])
        rows[name] = {"granary": g, "liggghts": l, "granary_particle_steps_per_s": g_rate,
                      "liggghts_particle_steps_per_s": l_rate, "ratio_wall": ratio(g_rate, l_rate),
                      "ratio_cpu": ratio(g_cpu_rate, l_cpu_rate)}
        print("%-12s %8d %8d %9.2f %9.2f %9.2f %9.2f %8.3g %8.3g %6.2f %6.2f %6.2f  %s" % (
            name, g["steps"], l["steps"], g["wall_s"], l["wall_s"], g["cpu_s"], l["cpu_s"], g_rate, l_rate,
            rows[name]["ratio_wall"], rows[name]["ratio_cpu"], ratio(l["cpu_s"], l["wall_s"]),
            " ".join("%.2f" % r[name]["wall_s"] for r in G_runs)), file=out)
    gw = statistics.median(w for w, _ in g_process)
    gc = statistics.median(c for _, c in g_process)
    rows["whole process"] = {"granary_wall_s": gw, "granary_cpu_s": gc, "liggghts_wall_s": lig_process[0],
                             "liggghts_cpu_s": lig_process[1], "ratio_wall": ratio(lig_process[0], gw),
                             "ratio_cpu": ratio(lig_process[1], gc)}
    print("%-12s %8s %8s %9.2f %9.2f %9.2f %9.2f %8s %8s %6.2f %6.2f %6.2f  %s" % (
        "whole proc.", "", "", gw, lig_process[0], gc, lig_process[1], "", "", rows["whole process"]["ratio_wall"],
        rows["whole process"]["ratio_cpu"], ratio(lig_process[1], lig_process[0]),
        " ".join("%.2f" % w for w, _ in g_process)), file=out)
    gf = [f for f in g_flows if f is not None]
    if gf and lig_flow:
        print("flow rate (20-80 %% fit): Granary %s kg/s, LIGGGHTS %.4f kg/s (Granary median %+.1f %%)" % (
            " ".join("%.4f" % f for f in gf), lig_flow, 100 * (statistics.median(gf) / lig_flow - 1)), file=out)
    return rows


def main(argv):
    args = argv[1:]
    lig_log, lig_dir, granary, json_out = None, None, [], None
    i = 0
    while i < len(args):
        a = args[i]
        if a in ("--liggghts", "--liggghts-run", "--granary", "--json") and i + 1 < len(args):
            v = args[i + 1]
            if a == "--liggghts": lig_log = v
            elif a == "--liggghts-run": lig_dir = v
            elif a == "--granary": granary.append(v)
            else: json_out = v
            i += 2
        else:
            raise ParseError("unknown or incomplete option %r (see the usage in the header)" % a)
    if not lig_log or not granary:
        sys.exit(__doc__)
    lig_dir = lig_dir or os.path.dirname(os.path.abspath(lig_log))

    lig = parse_liggghts_log(read(lig_log))
    trace_path = os.path.join(lig_dir, "cpu.trace")
    trace = parse_trace(read(trace_path))[0] if os.path.exists(trace_path) else None
    L = with_totals(liggghts_phases(lig["chunks"], trace))
    lig_series = analyze.load_liggghts(os.path.join(lig_dir, "discharge.dat"))
    lig_flow = analyze.flow_rate(lig_series["t"], [a + b for a, b in zip(lig_series["coarse"], lig_series["fines"])], 0.2, 0.8)

    G_runs, g_flows, g_process = [], [], []
    for path in granary:
        G_runs.append(with_totals(granary_phases(json.loads(read(path)))))
        s = analyze.load_granary(path)
        g_flows.append(analyze.flow_rate(s["t"], [a + b for a, b in zip(s["coarse"], s["fines"])], 0.2, 0.8))
        g_process.append(process_of(os.path.join(os.path.dirname(os.path.abspath(path)), "cpu.trace")))

    rows = report(L, G_runs, process_of(trace_path), g_process, lig_flow, g_flows)
    if json_out:
        with open(json_out, "w") as fh:
            json.dump({"phases": rows, "liggghts_chunks": lig["chunks"], "granary_runs": G_runs,
                       "granary_flow_kg_s": g_flows, "liggghts_flow_kg_s": lig_flow}, fh, indent=1)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv))
    except ParseError as e:
        sys.exit("whole_run.py: %s" % e)
