#!/usr/bin/env python3
"""Runs a command and reports the peak of the summed resident memory of its process tree.

usage: peakrss.py OUT.json -- COMMAND ARGS...

Samples /proc every 0.25 s: the sum of VmRSS over the command and all its descendants (so an
`mpirun -np 2` counts both ranks, and mpirun itself), keeping the maximum. Also records the
largest single-process VmHWM seen (what /usr/bin/time -v reports for one process), and the CPU
seconds (user + system) of the whole tree. Writes
{"peak_rss_sum_kb", "max_vmhwm_kb", "wall_s", "cpu_s", "returncode"} to OUT.json and exits with the
command's return code. Standard output and error of the command pass through.
"""
import json
import os
import resource
import subprocess
import sys
import time


def children_map():
    kids = {}
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open("/proc/%s/stat" % pid) as fh:
                fields = fh.read().rsplit(")", 1)[1].split()
            kids.setdefault(int(fields[1]), []).append(int(pid))
        except (OSError, IndexError):
            pass
    return kids


def status_kb(pid, key):
    try:
        with open("/proc/%d/status" % pid) as fh:
            for line in fh:
                if line.startswith(key + ":"):
                    return int(line.split()[1])
    except OSError:
        pass
    return 0


def main(argv):
    if len(argv) < 4 or argv[2] != "--":
        sys.exit(__doc__)
    out, cmd = argv[1], argv[3:]
    t0 = time.time()
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.Popen(cmd)
    peak, hwm = 0, 0
    while proc.poll() is None:
        kids = children_map()
        tree, todo = [], [proc.pid]
        while todo:
            p = todo.pop()
            tree.append(p)
            todo.extend(kids.get(p, []))
        peak = max(peak, sum(status_kb(p, "VmRSS") for p in tree))
        hwm = max([hwm] + [status_kb(p, "VmHWM") for p in tree])
        time.sleep(0.25)
    rc = proc.wait()
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    with open(out, "w") as fh:
        json.dump({"peak_rss_sum_kb": peak, "max_vmhwm_kb": hwm, "wall_s": time.time() - t0,
                   "cpu_s": cpu, "returncode": rc}, fh)
    return rc


if __name__ == "__main__":
    sys.exit(main(sys.argv))
