#!/usr/bin/env python3
"""A model of the many-thread speed-up from 1- and 2-thread per-phase profiles (stdlib only).

usage: scaling_model.py aggregate PERIOD_S < PERF_SCRIPT_OUTPUT > PROFILE.tsv
       scaling_model.py model --one P1.tsv [P1.tsv ...] --two P2.tsv [P2.tsv ...]
                        [--bench-one OUT.txt ...] [--bench-two OUT.txt ...] [--threads 4,8,16]
                        [--speedup-two S] [--json OUT.json]

aggregate  reduces `perf script -F tid,ip,sym,dso` of one bench_settled_bed run to sample counts
           per thread and symbol: PROFILE.tsv holds a `# period_s P` line (the sampling period,
           the argument) and `tid<TAB>dso<TAB>symbol<TAB>samples` lines (the main thread is the
           smallest tid); the model sorts symbols into phases when it reads them
model      profiles of `bench_settled_bed --thread-counts 1` (--one) and `--thread-counts 2`
           (--two), repeats of each (medians per phase), and optionally those runs' outputs
           (the measured wall seconds of the timed steps: their 2-thread speed-up, the check of
           the model and the source of the residual below); --speedup-two S gives that speed-up
           instead (e.g. one measured on a quiet machine: on a loaded one a descheduled thread
           makes the other wait, and the wall times say more about the load than the code)

Phases, by the symbol the sample is in (PHASE_OF: first match wins):
  pair       the pair-force kernel and its lane sums
  walls      wall contacts and forces, fused with gravity and the second half kick
  drift      the first half kick and the drift (integration), with the skin check
  rebuild    neighbour-list and wall-contact rebuilds, the re-sort
  step       the force-pass driver and the serial parts of a step (run on thread 0)
  wait       barriers and the OpenMP runtime (threads waiting)
  kernel     the operating system (page faults, timer interrupts, and the kernel's side of the
             barrier's sched_yield, which its symbols do not tell apart): at two threads mostly
             the yields, so the model takes it as parallel work at one thread (s = 0) and its
             excess at two threads as waiting
  libc       memory copies and the like (mostly the rebuild's), counted as a phase of their own
  other      start-up, loading the bed, the state digest: not part of a step, left out

The profiles count CPU samples, so a thread descheduled by other work adds no samples to a
phase (its partner's waiting shows as `wait`, which the model leaves out).

The model. T1_k: CPU seconds of phase k at one thread. At two threads each phase runs on both
threads between barriers, so its wall time is the busier thread's CPU seconds in it, T2_k = max
over the threads (its imbalance and serial parts included; the other thread's wait shows as
`wait`). The phase's measured speed-up sigma_k = T1_k / T2_k gives its serial fraction by
Amdahl's law (the Karp-Flatt metric at two threads): s_k = 2 / sigma_k - 1, within [0, 1].
Then T_k(P) = T1_k (s_k + (1 - s_k) / P), and the predicted speed-up is
sum_k T1_k / sum_k T_k(P) ("per-phase Amdahl"). The two-thread run's time beyond the sum of the T2_k that the
measured speed-up implies (barrier latency, cache traffic between the threads, a thread
descheduled), r2 = T1 / S2 - sum_k T2_k, is the residual; "residual held" adds r2 to T(P) at every count, "residual x (P-1)" adds
(P - 1) r2, as a barrier whose cost grows with the threads that must arrive at it (the step's
YieldingBarrier is one counter all threads add to: a fair bound for it). Both assume: the per-phase serial fractions stay what two threads show (imbalance
usually grows with the thread count), memory bandwidth does not limit (it will, at some count:
the pair kernel reads about 60 bytes per listed pair per step), the same code path at every
count (beyond run.force_lanes threads the pair forces are cut into segments with shared sums,
whose extra work a 2-thread profile cannot show), and one thread per physical core. So the
per-phase Amdahl figure is an upper bound, and the two with the residual bracket what to expect.
"""
import json
import re
import statistics
import sys

PHASE_OF = [
    ("other", re.compile(r"state_digest|System::(save|load|transfer)|Archive|fill_and_settle|settled_bed|set_up_box|"
                         r"plan_insertion|RegionInserter|^main$|^_start$|_dl_|do_lookup|__libc_start")),
    ("pair", re.compile(r"pair_forces|lane_sums|sum_segment|cut_segments|SegmentSums|LaneSums|fold_lane")),
    ("walls", re.compile(r"wall_forces|add_wall_forces|Wall::|WallContacts::(?!build)|touches|candidates|"
                         r"closest_point|ClosestPoint|MeshWall|PlaneWall|AnalyticWall|CylinderWall|ConeWall")),
    ("drift", re.compile(r"drift_chunk|drift_pass|kick_drift|copy_kinematics|finish_drift|prepare_drift|take_ready")),
    ("rebuild", re.compile(r"NeighborList|WallContacts::build|split_lanes|find_lane_reach|apply_order|"
                           r"remove_flagged|ParticleStore|rebuild|reorder|sort|carry_over|copy_out")),
    # run_team: the team's loop, where the barriers (a header's, inlined) spin; at one thread it
    # has next to nothing of its own.
    ("wait", re.compile(r"run_team|YieldingBarrier|barrier|gomp|GOMP|omp_|sched_yield")),
    ("step", re.compile(r"force_pass|prepare_forces|finish_forces|System::step|System::run|"
                        r"reset_particle_chunks|BlockChunks|compute_forces|size_kinematics")),
]
PHASES = ["pair", "walls", "drift", "rebuild", "step", "libc", "kernel", "wait"]   # "other": left out
WORK = [p for p in PHASES if p != "wait"]
ASSUMED_PARALLEL = {"kernel"}   # see "kernel" above


def phase_of(sym, dso):
    for name, rx in PHASE_OF:
        if rx.search(sym):
            return name
    if "libgomp" in dso:
        return "wait"
    if dso.startswith("[kernel") or "vmlinux" in dso or sym.startswith("[k]"):
        return "kernel"
    if "libc" in dso or "libstdc++" in dso or "libm" in dso:
        return "libc"
    return "other"


_LINE = re.compile(r"^\s*(\d+)\s+[0-9a-f]+\s+(.*?)\s+\(([^()]*)\)\s*$")


def aggregate(lines):
    """{(tid, dso, symbol): samples} from `perf script -F tid,ip,sym,dso` lines."""
    counts = {}
    for line in lines:
        m = _LINE.match(line)
        if not m:
            continue
        key = (int(m.group(1)), m.group(3), m.group(2))
        counts[key] = counts.get(key, 0) + 1
    return counts


class ProfileError(ValueError):
    pass


def read_profile(text, name="profile"):
    """PROFILE.tsv -> (period_s, {thread_rank: {phase: cpu_s}}), thread rank 0 = smallest tid."""
    period, rows = None, {}
    for line in text.splitlines():
        if line.startswith("#"):
            f = line.split()
            if f[:2] == ["#", "period_s"] and len(f) == 3:
                period = float(f[2])
            continue
        f = line.split("\t")
        if len(f) != 4:
            continue
        try:
            tid, n = int(f[0]), int(f[3])
        except ValueError:
            raise ProfileError("%s: a line that is not tid, dso, symbol, samples: %r" % (name, line))
        phase = phase_of(f[2], f[1])
        rows.setdefault(tid, {})
        rows[tid][phase] = rows[tid].get(phase, 0) + n
    if period is None or period <= 0:
        raise ProfileError("%s: no '# period_s' line" % name)
    if not rows:
        raise ProfileError("%s: no samples" % name)
    ranks = {}
    for rank, tid in enumerate(sorted(rows)):
        ranks[rank] = {p: n * period for p, n in rows[tid].items()}
    return period, ranks


def read_bench_wall(text):
    """{threads: (wall_s, steps)} from bench_settled_bed's output lines."""
    out = {}
    for m in re.finditer(r"^threads (\d+): (\d+) steps in ([0-9.]+) s", text, re.M):
        out[int(m.group(1))] = (float(m.group(3)), int(m.group(2)))
    return out


def per_phase_one(profile):
    _, ranks = profile
    return {p: sum(r.get(p, 0.0) for r in ranks.values()) for p in PHASES}


def per_phase_two(profile):
    """Per phase: CPU s on each of the two busiest threads (the stepping team), and their max."""
    _, ranks = profile
    busy = sorted(ranks, key=lambda k: -sum(ranks[k].get(p, 0.0) for p in WORK))[:2]
    out = {}
    for p in PHASES:
        cpu = [ranks[k].get(p, 0.0) for k in busy] + [0.0] * (2 - len(busy))
        out[p] = {"threads": cpu, "max": max(cpu), "sum": sum(cpu)}
    return out


def model(one, two, threads, speedup_two=None):
    """one: {phase: T1_k}; two: {phase: {max, sum}}; speedup_two: a measured 2-thread speed-up
    to take the residual from (None: no residual). Returns the figures printed below."""
    t1 = sum(one[p] for p in WORK)
    t2 = sum(two[p]["max"] for p in WORK)
    serial = {}
    for p in WORK:
        if one[p] <= 0 or two[p]["max"] <= 0:
            serial[p] = 0.0 if one[p] <= 0 else 1.0
            continue
        sigma = one[p] / two[p]["max"]
        serial[p] = min(1.0, max(0.0, 2.0 / sigma - 1.0))
    residual = max(0.0, t1 / speedup_two - t2) if speedup_two else 0.0

    def t_of(n):
        return sum(one[p] * (serial[p] + (1.0 - serial[p]) / n) for p in WORK)

    serial_total = sum(one[p] * serial[p] for p in WORK) / t1
    pred = {}
    for n in threads:
        pred[n] = {"amdahl": t1 / t_of(n), "residual_held": t1 / (t_of(n) + residual),
                   "with_residual": t1 / (t_of(n) + (n - 1) * residual)}
    return {"t1_s": t1, "t2_s": t2, "speedup_two_measured": speedup_two, "serial": serial, "serial_fraction": serial_total, "residual_s": residual,
            "speedup_two_model": t1 / t_of(2), "predicted": pred}


def median_phase(dicts):
    return {p: statistics.median(d[p] for d in dicts) for p in dicts[0]}


def main(argv):
    if len(argv) >= 2 and argv[1] == "aggregate":
        try:
            period = float(argv[2])
        except (IndexError, ValueError):
            raise ProfileError("aggregate needs the sampling period in seconds (1 / perf's -F)")
        counts = aggregate(sys.stdin)
        print("# period_s %.9g" % period)
        print("# tid\tdso\tsymbol\tsamples")
        for (tid, dso, sym), n in sorted(counts.items()):
            print("%d\t%s\t%s\t%d" % (tid, dso, sym, n))
        return 0
    if len(argv) < 2 or argv[1] != "model":
        sys.exit(__doc__)
    opts = {"--one": [], "--two": [], "--bench-one": [], "--bench-two": []}
    threads, json_out, key, speedup_given = [4, 8, 16], None, None, None
    args = argv[2:]
    i = 0
    while i < len(args):
        a = args[i]
        if a in opts:
            key = a
        elif a == "--threads" and i + 1 < len(args):
            try:
                threads = [int(x) for x in args[i + 1].split(",")]
            except ValueError:
                raise ProfileError("--threads: a comma-separated list of integers, got %r" % args[i + 1])
            if any(n < 1 for n in threads):
                raise ProfileError("--threads: counts must be at least 1, got %r" % args[i + 1])
            i += 1; key = None
        elif a == "--speedup-two" and i + 1 < len(args):
            try:
                speedup_given = float(args[i + 1])
            except ValueError:
                raise ProfileError("--speedup-two: a number, got %r" % args[i + 1])
            if not 1.0 <= speedup_given <= 2.0:
                raise ProfileError("--speedup-two: a 2-thread speed-up between 1 and 2, got %r" % args[i + 1])
            i += 1; key = None
        elif a == "--json" and i + 1 < len(args):
            json_out = args[i + 1]; i += 1; key = None
        elif key and not a.startswith("--"):
            opts[key].append(a)
        else:
            raise ProfileError("unknown or incomplete option %r" % a)
        i += 1
    if not opts["--one"] or not opts["--two"]:
        raise ProfileError("needs --one and --two profiles")
    read = lambda path: open(path).read()
    ones = [per_phase_one(read_profile(read(p), p)) for p in opts["--one"]]
    twos = [per_phase_two(read_profile(read(p), p)) for p in opts["--two"]]
    one = median_phase(ones)
    two = {p: {"max": statistics.median(t[p]["max"] for t in twos),
               "sum": statistics.median(t[p]["sum"] for t in twos),
               "threads": [statistics.median(t[p]["threads"][k] for t in twos) for k in (0, 1)]} for p in PHASES}
    for p in ASSUMED_PARALLEL:
        two[p]["max"] = 0.5 * one[p]
    walls = {1: [], 2: []}
    for n, paths in ((1, opts["--bench-one"]), (2, opts["--bench-two"])):
        for path in paths:
            w = read_bench_wall(read(path)).get(n)
            if w:
                walls[n].append(w[0])
    wall_one = statistics.median(walls[1]) if walls[1] else None
    wall_two = statistics.median(walls[2]) if walls[2] else None
    measured = wall_one / wall_two if (wall_one and wall_two) else None
    m = model(one, two, threads, speedup_given or measured)

    t1 = m["t1_s"]
    print("per-phase profile (CPU s; medians of %d + %d runs): 1 thread, 2 threads (thread 0 / thread 1), "
          "Karp-Flatt serial fraction" % (len(ones), len(twos)))
    print("%-8s %9s %6s %9s %9s %9s %7s %7s" % ("phase", "T1_s", "T1_%", "T2_t0_s", "T2_t1_s", "T2_max_s", "sigma", "s_k"))
    for p in PHASES:
        sig = one[p] / two[p]["max"] if two[p]["max"] > 0 else float("nan")
        print("%-8s %9.3f %6.1f %9.3f %9.3f %9.3f %7.2f %7s%s" % (
            p, one[p], 100 * one[p] / t1, two[p]["threads"][0], two[p]["threads"][1], two[p]["max"], sig,
            "%.3f" % m["serial"][p] if p in m["serial"] else "-",
            "  (T2_max taken as T1 / 2: see the header)" if p in ASSUMED_PARALLEL else ""))
    print("sum of phases: T1 %.3f s, T2 (sum of the busier thread's) %.3f s -> %.2f; serial fraction %.3f" % (
        t1, m["t2_s"], t1 / m["t2_s"], m["serial_fraction"]))
    if measured:
        print("measured wall of the timed steps (medians): 1 thread %.3f s, 2 threads %.3f s -> speed-up %.2f" % (
            wall_one, wall_two, measured))
    if m["speedup_two_measured"]:
        print("residual from the 2-thread speed-up %.2f (%s): %.3f s, %.1f %% of T2" % (
            m["speedup_two_measured"], "given" if speedup_given else "measured", m["residual_s"],
            100 * m["residual_s"] / m["t2_s"]))
    print("predicted speed-up over one thread:")
    print("%-8s %10s %14s %16s" % ("threads", "per-phase", "residual held", "residual x (P-1)"))
    for n in threads:
        q = m["predicted"][n]
        print("%-8d %10.2f %14.2f %16.2f" % (n, q["amdahl"], q["residual_held"], q["with_residual"]))
    if json_out:
        with open(json_out, "w") as fh:
            json.dump({"one": one, "two": two, "model": {k: v for k, v in m.items() if k != "predicted"},
                       "predicted": {str(k): v for k, v in m["predicted"].items()},
                       "wall_one_s": wall_one, "wall_two_s": wall_two}, fh, indent=1)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv))
    except (ProfileError, OSError) as e:
        sys.exit("scaling_model.py: %s" % e)
