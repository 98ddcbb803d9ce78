#!/usr/bin/env python3
"""The report of bench/vs_liggghts.sh: the timed runs of one case in its work directory, side by
side, and against the targets (TARGETS, below: the one place that defines them).

usage: vs_report.py CASE_DIR STRETCH_S "CONFIGS" REPEATS PREFLOW_S

CASE_DIR holds case.json and, per configuration P and repeat r, liggghts_npP_rR/ (log.liggghts,
discharge.dat, peak.json, loadavg) and granary_tP_rR/ (run.json, peak.json, loadavg), as
vs_liggghts.sh leaves them; a run without its files is reported as having no result.
"""
import json, os, re, statistics, sys

# What Granary is held to against LIGGGHTS 3.8.0: particle-steps/s ratios on 1 and
# on 2 cores, the speed-up from the second thread, peak memory per particle, and the flow rates
# of the timed runs.
TARGETS = {
    "ratio": {"1": 4.0, "2": 3.6},   # Granary / LIGGGHTS p-steps/s on P cores, at least
    "speedup_1_to_2": 1.9,           # Granary's 2-thread / 1-thread p-steps/s, at least
    "kb_per_particle": 1.0,          # Granary's peak RSS per particle, at most
    "flow_diff_percent": 5.0,        # |W_Granary / W_LIGGGHTS - 1|, at most
}


def verdict(value, bound, at_least=True, what="", unit=""):
    """' (target >= 4: met)' and the like, to print beside a figure; '' without a target."""
    if bound is None:
        return ""
    ok = value >= bound if at_least else value <= bound
    return " (target %s%s %g%s: %s)" % (what, ">=" if at_least else "<=", bound, unit, "met" if ok else "not met")


def main(argv):
    if len(argv) != 6:
        sys.exit(__doc__)
    W, stretch, configs, repeats = argv[1], float(argv[2]), argv[3].split(), int(argv[4])
    preflow = float(argv[5])
    start_of = lambda r: preflow + (r - 1) * stretch   # repeat r's stretch, in s after the stopper went
    case = json.load(open(os.path.join(W, "case.json")))
    dt = case["run"]["time_step_s"]
    nsteps = int(round(stretch / dt))

    def fit(t, m, start):
        # slope of the discharged mass over the stretch (t from its start); from the settled bed,
        # over its second half only (past the start-up)
        skip = 0.0 if start > 0 else 0.5 * stretch
        pts = [(a, b) for a, b in zip(t, m) if skip - 1e-9 <= a <= stretch + 1e-9]
        if len(pts) < 3: return float("nan")
        n = len(pts); mx = sum(p[0] for p in pts) / n; my = sum(p[1] for p in pts) / n
        sxx = sum((p[0] - mx) ** 2 for p in pts)
        return sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx if sxx else float("nan")

    def liggghts(np_, r):
        d = os.path.join(W, "liggghts_np%s_r%d" % (np_, r))
        log = open(os.path.join(d, "log.liggghts")).read()
        loops = re.findall(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", log)
        wall, procs, steps, atoms_end = loops[-1]
        m = re.search(r"^\s*(\d+) atoms\s*$", log, re.M)
        atoms = int(m.group(1)) if m else int(atoms_end)
        t, mm = [], []
        for line in open(os.path.join(d, "discharge.dat")):
            s = line.split()
            if s and not s[0].startswith(("#", "t_s")):
                t.append(float(s[0])); mm.append(float(s[1]) + float(s[2]))
        peak = json.load(open(os.path.join(d, "peak.json")))
        return dict(wall=float(wall), steps=int(steps), atoms=atoms, flow=fit(t, mm, start_of(r)),
                    rss=peak["peak_rss_sum_kb"], load=float(open(os.path.join(d, "loadavg")).read()),
                    cpu=peak.get("cpu_s", float("nan")), pwall=peak["wall_s"])

    def granary(np_, r):
        d = os.path.join(W, "granary_t%s_r%d" % (np_, r))
        j = json.load(open(os.path.join(d, "run.json")))
        dis = j["discharge"]
        t = [s["time_s"] - start_of(r) for s in j["result"]["series"]]   # (the series starts at the stopper)
        mm = [sum(s["discharged_kg"]) for s in j["result"]["series"]]
        peak = json.load(open(os.path.join(d, "peak.json")))
        if dis["steps"] > nsteps:
            raise ValueError("Granary ran %d discharge steps, more than the stretch" % dis["steps"])
        wall = dis["wall_seconds"] * nsteps / dis["steps"]     # per full stretch
        return dict(wall=wall, steps=nsteps, atoms=dis.get("particles_simulated_at_start", dis["particles_at_start"]), flow=fit(t, mm, start_of(r)),
                    rss=peak["peak_rss_sum_kb"], load=float(open(os.path.join(d, "loadavg")).read()),
                    timed_steps=dis["steps"], cpu=peak.get("cpu_s", float("nan")), pwall=peak["wall_s"])

    print("== %s: %d steps (%.3g s) of discharge, %d repeat(s) from %s s after the stopper went (one bed each); "
          "p-steps/s: median; W_kg_s: mean of the repeats, the flow over %.3g s" % (
        case["name"], nsteps, stretch, repeats, ", ".join("%.3g" % start_of(r) for r in range(1, repeats + 1)), repeats * stretch))
    print("%-4s %-9s %9s %10s %12s %9s %10s %9s %8s %8s %8s %12s %s" % ("P", "code", "particles", "wall_s", "p-steps/s", "G/L", "W_kg_s", "KB/part", "peak_MB", "cpu_s", "proc_s", "p-steps/cpu", "repeats: wall_s(load)W_kg_s"))
    summary = {}
    for np_ in configs:
        res = summary[np_] = {}
        for code, fn in (("LIGGGHTS", liggghts), ("Granary", granary)):
            runs = []
            for r in range(1, repeats + 1):
                try: runs.append(dict(fn(np_, r), repeat=r))
                except (OSError, KeyError, IndexError, ValueError, ZeroDivisionError) as e:
                    print("  %s P=%s repeat %d: no result (%s)" % (code, np_, r, e))
            if runs: res[code] = runs
        for code in ("LIGGGHTS", "Granary"):
            if code not in res: continue
            runs = res[code]
            for x in runs: x["rate"] = x["atoms"] * nsteps / x["wall"]
            rate = statistics.median(x["rate"] for x in runs)
            wall = statistics.median(x["wall"] for x in runs)
            atoms = int(statistics.median(x["atoms"] for x in runs))
            res[code + "_rate"] = rate
            rss = statistics.median(x["rss"] / x["atoms"] for x in runs) * atoms
            res[code + "_flow"] = statistics.mean(x["flow"] for x in runs)
            res[code + "_kb"] = rss / atoms
            ratio = ""
            if code == "Granary" and "LIGGGHTS_rate" in res:
                ratio = "%.2f" % (rate / res["LIGGGHTS_rate"])
            cpus = [x["cpu"] for x in runs if x["cpu"] == x["cpu"]]
            cpu = statistics.median(cpus) if cpus else float("nan")
            print("%-4s %-9s %9d %10.2f %12.3g %9s %10.4f %9.2f %8.1f %8.1f %8.1f %12.3g %s" % (
                np_, code, atoms, wall, rate, ratio, res[code + "_flow"],
                rss / atoms, rss / 1024.0, cpu,
                statistics.median(x["pwall"] for x in runs), atoms * nsteps / cpu,
                " ".join("%.2f(%.1f)%.4f" % (x["wall"], x["load"], x["flow"]) for x in runs)))

    # The targets Granary is held to, from the table above (one invocation).
    def have(np_, key): return np_ in summary and key in summary[np_]
    print("-- against the targets")
    for np_ in configs:
        if have(np_, "Granary_rate") and have(np_, "LIGGGHTS_rate"):
            ratio = summary[np_]["Granary_rate"] / summary[np_]["LIGGGHTS_rate"]
            print("P=%s  Granary / LIGGGHTS p-steps/s %.2f%s" % (np_, ratio, verdict(ratio, TARGETS["ratio"].get(np_))))
        if have(np_, "Granary_flow") and have(np_, "LIGGGHTS_flow"):
            g, l = summary[np_]["Granary_flow"], summary[np_]["LIGGGHTS_flow"]
            print("P=%s  flow rates %.4f vs %.4f kg/s, %+.1f %%%s" % (
                np_, g, l, 100 * (g / l - 1), verdict(abs(100 * (g / l - 1)), TARGETS["flow_diff_percent"], at_least=False, what="|difference| ", unit=" %")))
        if have(np_, "Granary_kb"):
            kb = summary[np_]["Granary_kb"]
            print("P=%s  Granary peak memory %.2f KB per particle%s" % (
                np_, kb, verdict(kb, TARGETS["kb_per_particle"], at_least=False)))
    if "1" in configs and "2" in configs:
        for code, target in (("Granary", TARGETS["speedup_1_to_2"]), ("LIGGGHTS", None)):
            if have("1", code + "_rate") and have("2", code + "_rate"):
                up = summary["2"][code + "_rate"] / summary["1"][code + "_rate"]
                print("%s 1 -> 2 speed-up %.2f%s" % (code, up, verdict(up, target)))
    # The same ratios repeat by repeat: the runs of one repeat follow each other within minutes,
    # while the machine's speed drifts by tens of per cent between repeats (a median of each
    # configuration's runs may pair a fast spell with a slow one).
    def rate_of(np_, code, r):
        runs = summary.get(np_, {}).get(code, [])
        return next((x["rate"] for x in runs if x["repeat"] == r), None)
    def paired(label, num, den, target=None):
        ratios = [n / d for n, d in ((num(r), den(r)) for r in range(1, repeats + 1)) if n and d]
        if ratios:
            median = statistics.median(ratios)
            print("%-34s %s (median %.2f)%s" % (label, " ".join("%.2f" % x for x in ratios), median, verdict(median, target)))
    print("-- paired within each repeat (repeats 1..%d)" % repeats)
    for np_ in configs:
        paired("P=%s  Granary / LIGGGHTS" % np_, lambda r: rate_of(np_, "Granary", r), lambda r: rate_of(np_, "LIGGGHTS", r),
               TARGETS["ratio"].get(np_))
    if "1" in configs and "2" in configs:
        for code, target in (("Granary", TARGETS["speedup_1_to_2"]), ("LIGGGHTS", None)):
            paired("%s 1 -> 2 speed-up" % code, lambda r: rate_of("2", code, r), lambda r: rate_of("1", code, r), target)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
