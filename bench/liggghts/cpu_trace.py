#!/usr/bin/env python3
"""Runs a command and records its CPU seconds against the growth of a file it writes (stdlib only).

usage: cpu_trace.py OUT.trace WATCHED_FILE -- COMMAND ARGS...

Every 0.05 s: wall seconds since the start, the command's CPU seconds (user + system of its
process, all threads; /proc/PID/stat, so COMMAND must not fork its work off: `nice` and
`liggghts` are fine, `mpirun` is not) and WATCHED_FILE's size in bytes. OUT.trace has one line
`wall_s cpu_s bytes` per sample, then `# end wall_s cpu_s returncode` (the CPU seconds from
getrusage of the finished child). A program's log maps to CPU seconds this way: the CPU time
spent when a line of it was first seen is that of the first sample whose size covers the line's
end (bench/liggghts/whole_run.py does it for LIGGGHTS's `run` chunks), to within one sample.
Exits with the command's return code.
"""
import os
import resource
import subprocess
import sys
import time

TICK = os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid):
    try:
        with open("/proc/%d/stat" % pid) as fh:
            f = fh.read().rsplit(")", 1)[1].split()
        return (int(f[11]) + int(f[12])) / TICK   # utime, stime (fields 14, 15)
    except (OSError, IndexError, ValueError):
        return None


def size_of(path):
    try:
        return os.path.getsize(path)
    except OSError:
        return 0


def main(argv):
    if len(argv) < 5 or argv[3] != "--":
        sys.exit(__doc__)
    out, watched, cmd = argv[1], argv[2], argv[4:]
    t0 = time.time()
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.Popen(cmd)
    with open(out, "w") as fh:
        while proc.poll() is None:
            cpu = cpu_seconds(proc.pid)
            if cpu is not None:
                fh.write("%.3f %.3f %d\n" % (time.time() - t0, cpu, size_of(watched)))
            time.sleep(0.05)
        rc = proc.wait()
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
        fh.write("# end %.3f %.3f %d\n" % (time.time() - t0, cpu, rc))
    return rc


if __name__ == "__main__":
    sys.exit(main(sys.argv))
