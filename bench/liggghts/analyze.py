#!/usr/bin/env python3
"""Discharged mass vs time from LIGGGHTS and Granary runs, analysed the same way (stdlib only).

usage: analyze.py [--low 0.2] [--high 0.8] [--samples 20] [--json OUT.json] [--save-series DIR]
                  [--granary RUN.json ...] [--liggghts discharge.dat ...] [--series CODE FILE ...]

--granary   output of bench/run_case (result.series: time_s, discharged_kg per species)
--liggghts  the discharge.dat written by a make_deck.py deck (t_s out_coarse_kg out_fines_kg ...)
--series    a series saved by --save-series (CODE is Granary or LIGGGHTS)

Each run is reduced to cumulative (coarse, fines) discharged mass on its 1 ms grid, then:
  flow rate   least-squares slope of total discharged mass vs time over the points whose mass
              lies in [low, high] x final mass (analysis::fit_flow_rate's definition)
  t95         time at which 95 % of the final mass was out
  segregation the discharge stream from the first to the last exit cut into `samples` equal
              time slices (the thesis trolley, analysis::cut_trolley_samples); per slice
              phi_F/phi_F0 and M/M0 at the slice end. Mass per slice comes from the cumulative
              series (1 ms resolution), the same for both codes.
Prints one table of runs, then (binary runs) the phi_F/phi_F0 curves side by side with the
per-code mean and min-max over seeds.
"""
import json
import math
import sys


def load_series(path, code):
    r = load_liggghts(path)
    r["code"] = code
    return r


def load_liggghts(path):
    t, c, f = [], [], []
    for line in open(path):
        s = line.split()
        if not s or s[0].startswith("#") or s[0].startswith("t_s"):
            continue
        try:
            vals = [float(x) for x in s[:3]]
        except ValueError:
            continue
        if t and vals[0] <= t[-1]:
            continue
        t.append(vals[0]); c.append(vals[1]); f.append(vals[2])
    return {"code": "LIGGGHTS", "path": path, "t": t, "coarse": c, "fines": f, "fill_kg": None}


def load_granary(path):
    j = json.load(open(path))
    r = j["result"]
    t, c, f = [], [], []
    for s in r["series"]:
        d = s["discharged_kg"]
        t.append(s["time_s"]); c.append(d[0]); f.append(d[1] if len(d) > 1 else 0.0)
    fill = sum(x["achieved_kg"] for x in r["fill"])
    return {"code": "Granary", "path": path, "t": t, "coarse": c, "fines": f, "fill_kg": fill,
            "own_flow": r.get("flow", {}).get("rate_kg_s"), "own_seg": r.get("segregation", []),
            "particles": r.get("particle_count"), "jammed": r.get("jammed"),
            "porosity": r.get("porosity"), "beverloo": r.get("beverloo_kg_s")}


def fit_line(x, y):
    n = len(x)
    mx, my = sum(x) / n, sum(y) / n
    sxx = sum((a - mx) ** 2 for a in x)
    sxy = sum((a - mx) * (b - my) for a, b in zip(x, y))
    slope = sxy / sxx
    return slope, my - slope * mx


def flow_rate(t, m, low, high):
    if not m or m[-1] <= 0:
        return None
    lo, hi = low * m[-1], high * m[-1]
    pts = [(a, b) for a, b in zip(t, m) if lo <= b <= hi]
    if len(pts) < 3:
        return None
    return fit_line([p[0] for p in pts], [p[1] for p in pts])[0]


def time_at(t, m, frac):
    target = frac * m[-1]
    for a, b in zip(t, m):
        if b >= target:
            return a
    return None


def segregation(run, samples):
    t, c, f = run["t"], run["coarse"], run["fines"]
    tot = [a + b for a, b in zip(c, f)]
    if not tot or tot[-1] <= 0 or f[-1] <= 0:
        return []
    # first and last exit on the grid: the first point with mass > 0 and the first at the final mass
    i0 = next(i for i, v in enumerate(tot) if v > 0)
    i1 = next(i for i, v in enumerate(tot) if v >= tot[-1])
    t0, t1 = t[max(i0 - 1, 0)], t[i1]
    width = (t1 - t0) / samples

    def interp(series, x):
        if x <= t[0]:
            return series[0]
        if x >= t[-1]:
            return series[-1]
        lo, hi = 0, len(t) - 1
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if t[mid] <= x:
                lo = mid
            else:
                hi = mid
        w = (x - t[lo]) / (t[hi] - t[lo])
        return series[lo] + w * (series[hi] - series[lo])

    phi0 = f[-1] / tot[-1]
    out = []
    for k in range(samples):
        a, b = t0 + k * width, t0 + (k + 1) * width
        dm = interp(tot, b) - interp(tot, a)
        df = interp(f, b) - interp(f, a)
        if dm <= 0:
            continue
        out.append((interp(tot, b) / tot[-1], (df / dm) / phi0))
    return out


def main(argv):
    low, high, samples, jout, save_dir = 0.2, 0.8, 20, None, None
    runs = []
    i = 1
    while i < len(argv):
        a = argv[i]
        if a == "--low":
            low = float(argv[i + 1]); i += 2
        elif a == "--high":
            high = float(argv[i + 1]); i += 2
        elif a == "--samples":
            samples = int(argv[i + 1]); i += 2
        elif a == "--json":
            jout = argv[i + 1]; i += 2
        elif a == "--granary":
            runs.append(load_granary(argv[i + 1])); i += 2
        elif a == "--liggghts":
            runs.append(load_liggghts(argv[i + 1])); i += 2
        elif a == "--series":          # CODE FILE: a saved series (t_s coarse_kg fines_kg)
            runs.append(load_series(argv[i + 2], argv[i + 1])); i += 3
        elif a == "--save-series":     # DIR: write every run's series there (code_sSEED.dat)
            save_dir = argv[i + 1]; i += 2
        else:
            sys.exit(__doc__)
    if not runs:
        sys.exit(__doc__)

    print("%-9s %-44s %9s %9s %9s %9s %8s" % ("code", "run", "out_kg", "fines_kg", "W_kg_s", "W_own", "t95_s"))
    summary = []
    for r in runs:
        tot = [a + b for a, b in zip(r["coarse"], r["fines"])]
        if not tot:
            print("%-9s %-44s (no data)" % (r["code"], r["path"][-44:]))
            continue
        w = flow_rate(r["t"], tot, low, high)
        t95 = time_at(r["t"], tot, 0.95)
        r["W"] = w
        r["seg"] = segregation(r, samples)
        own = r.get("own_flow")
        print("%-9s %-44s %9.4f %9.4f %9s %9s %8s" % (
            r["code"], r["path"][-44:], tot[-1], r["fines"][-1],
            "%.4f" % w if w else "-", "%.4f" % own if own else "-", "%.2f" % t95 if t95 is not None else "-"))
        summary.append({"code": r["code"], "path": r["path"], "discharged_kg": tot[-1],
                        "fines_kg": r["fines"][-1], "flow_rate_kg_s": w, "t95_s": t95,
                        "granary_own_flow_kg_s": own, "segregation": r["seg"],
                        "duration_s": r["t"][-1] if r["t"] else None})

    codes = ["Granary", "LIGGGHTS"]
    print()
    for code in codes:
        ws = [r["W"] for r in runs if r["code"] == code and r.get("W")]
        if ws:
            mean = sum(ws) / len(ws)
            sd = math.sqrt(sum((x - mean) ** 2 for x in ws) / (len(ws) - 1)) if len(ws) > 1 else float("nan")
            print("%-9s flow rate mean %.4f kg/s over %d run(s), sd %.4f" % (code, mean, len(ws), sd))
    means = {}
    for code in codes:
        ws = [r["W"] for r in runs if r["code"] == code and r.get("W")]
        if ws:
            means[code] = sum(ws) / len(ws)
    if len(means) == 2:
        print("Granary / LIGGGHTS flow rate: %.4f (%+.1f %%)" % (
            means["Granary"] / means["LIGGGHTS"], 100 * (means["Granary"] / means["LIGGGHTS"] - 1)))

    binary = [r for r in runs if r.get("seg")]
    if binary:
        print("\nphi_F/phi_F0 per trolley sample (M/M0 at the sample end in brackets)")
        head = "  k"
        for r in binary:
            head += " | %-16s" % ("%s %s" % (r["code"][:4], r["path"].split("/")[-2][:11]))
        for code in codes:
            if any(r["code"] == code for r in binary):
                head += " | %-15s" % (code[:4] + " mean[min,max]")
        print(head)
        n = max(len(r["seg"]) for r in binary)
        for k in range(n):
            line = "%3d" % (k + 1)
            for r in binary:
                if k < len(r["seg"]):
                    line += " | %5.3f (%5.3f)   " % (r["seg"][k][1], r["seg"][k][0])
                else:
                    line += " | %-16s" % "-"
            for code in codes:
                vals = [r["seg"][k][1] for r in binary if r["code"] == code and k < len(r["seg"])]
                if any(r["code"] == code for r in binary):
                    line += " | %5.3f[%4.2f,%4.2f]" % (sum(vals) / len(vals), min(vals), max(vals)) if vals else " | -"
            print(line)
        # Do the curves agree within the seed-to-seed spread? Compare the mean curves, point by
        # point, with the spread (max - min) of either code.
        g = [r for r in binary if r["code"] == "Granary"]
        l = [r for r in binary if r["code"] == "LIGGGHTS"]
        if g and l:
            n = min(min(len(r["seg"]) for r in g), min(len(r["seg"]) for r in l))
            rms = 0.0
            inside = 0
            for k in range(n):
                gv = [r["seg"][k][1] for r in g]
                lv = [r["seg"][k][1] for r in l]
                gm, lm = sum(gv) / len(gv), sum(lv) / len(lv)
                spread = max(max(gv) - min(gv), max(lv) - min(lv))
                rms += (gm - lm) ** 2
                inside += abs(gm - lm) <= spread
            print("\nRMS difference of the mean curves: %.3f over %d samples; |diff| <= seed spread of either code at %d of %d"
                  % (math.sqrt(rms / n), n, inside, n))
    if jout:
        json.dump(summary, open(jout, "w"), indent=1)
    if save_dir:
        import os
        os.makedirs(save_dir, exist_ok=True)
        for r in runs:
            name = "%s_%s.dat" % (r["code"].lower(), os.path.basename(os.path.dirname(os.path.abspath(r["path"]))).split("_")[-1])
            with open(os.path.join(save_dir, name), "w") as fh:
                fh.write("t_s out_coarse_kg out_fines_kg  # %s run %s\n" % (r["code"], r["path"]))
                for a, b, c in zip(r["t"], r["coarse"], r["fines"]):
                    fh.write("%.4f %.9g %.9g\n" % (a, b, c))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
