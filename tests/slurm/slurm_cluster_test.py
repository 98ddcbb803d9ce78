#!/usr/bin/env python3
"""Granary workers on a real Slurm cluster of one node, started here by the test.

The test writes a slurm.conf into a temporary folder (slurmctld and slurmd on this machine,
2 CPUs, no cgroups: proctrack/pgid, task/none, jobacct_gather/none; state, spool, logs and
pid files in the folder; free ports of its own, so a second run beside it is not disturbed),
starts munged if it is not running, then slurmctld and slurmd. It submits a study of six tiny
cases to a granary-server, launches the workers with `granary slurm submit` (a job array of
three `granary-worker --once` tasks on one CPU each), and `scancel`s the array task running
a job in the middle of its discharge. That worker checkpoints, uploads the checkpoint and
releases the job; another task downloads it and finishes the job. Then:
  - every job is done exactly once (one succeeded attempt and one result each);
  - the interrupted job has an interrupted attempt in one array task and a resumed,
    succeeded one in another, both with their Slurm ids, CPUs and memory;
  - its result is bit-identical to the same case run without interruption;
  - no process's command line ever held the token;
  - the uploaded checkpoint is gone once the job is done.
Skips (exit 77) only where Slurm cannot start here: not root, or slurm-wlm/munge missing.
Everything it started is stopped, and its folder removed, whatever happens.
"""
import argparse
import json
import os
import re
import secrets
import shutil
import signal
import socket
import sqlite3
import subprocess
import sys
import tempfile
import time
import traceback
import urllib.request

SKIP = 77
STUDY = {
    "format_version": 1,
    "name": "slurm-tiny",
    "particles": {"fill_mass_kg": 2.28},
    "matrix": {"diameter_ratio": [2.16], "fines_fraction": [0.1, 0.2, 0.3]},
    "run": {"scale": 0.01, "scale_geometry": False, "max_fill_time_s": 0.3, "max_settle_time_s": 0.2,
            "max_discharge_time_s": 1.5, "jam_time_s": 0.3, "segregation_samples": 8, "seed": 1,
            "replicates": 2, "threads": 1},
}
STARTED = time.monotonic()


def log(message):
    print(f"slurm_cluster_test [{time.monotonic() - STARTED:6.1f} s]: {message}", flush=True)


class Failure(Exception):
    pass


def wait_for(what, predicate, timeout_s, every_s=0.25):
    deadline = time.monotonic() + timeout_s
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            raise Failure(f"timed out after {timeout_s} s waiting for {what}")
        time.sleep(every_s)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def skip_reason():
    if os.geteuid() != 0:
        return "not root: slurmd needs root to run jobs as their user (proctrack/pgid)"
    for program in ("slurmctld", "slurmd", "sbatch", "scancel", "squeue", "sinfo", "munged", "munge", "unmunge"):
        if shutil.which(program) is None and not os.path.exists(f"/usr/sbin/{program}"):
            return f"{program} is not installed (Debian packages slurm-wlm and munge; scripts/bootstrap.sh)"
    if not os.path.exists("/etc/munge/munge.key"):
        return "/etc/munge/munge.key is missing (the munge package creates it)"
    return None


def program(name):
    return shutil.which(name) or f"/usr/sbin/{name}"


class Cluster:
    """A one-node Slurm cluster in `folder`; stop() ends every process of it."""

    def __init__(self, folder):
        self.folder = folder
        self.conf = os.path.join(folder, "slurm.conf")
        self.env = dict(os.environ, SLURM_CONF=self.conf)
        self.daemons = []

    def ensure_munge(self):
        def works():
            token = subprocess.run([program("munge"), "-n"], capture_output=True)
            if token.returncode != 0:
                return False
            return subprocess.run([program("unmunge")], input=token.stdout, capture_output=True).returncode == 0
        if works():
            return
        log("munged is not running: starting it (as the munge user, the package's key)")
        os.makedirs("/run/munge", exist_ok=True)
        shutil.chown("/run/munge", "munge", "munge")
        subprocess.run(["runuser", "-u", "munge", "--", program("munged")], check=True)
        wait_for("munged to answer", works, 20)

    def write_conf(self):
        host = socket.gethostname().split(".")[0]
        for d in ("state", "spool", "nodetmp", "logs"):
            os.makedirs(os.path.join(self.folder, d))
        f = self.folder
        text = f"""ClusterName=granary{secrets.token_hex(3)}
SlurmctldHost={host}(127.0.0.1)
SlurmctldPort={free_port()}
SlurmdPort={free_port()}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation={f}/state
SlurmdSpoolDir={f}/spool
SlurmctldPidFile={f}/slurmctld.pid
SlurmdPidFile={f}/slurmd.pid
SlurmctldLogFile={f}/slurmctld.log
SlurmdLogFile={f}/slurmd.log
ProctrackType=proctrack/pgid
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SlurmdParameters=config_overrides
MpiDefault=none
ReturnToService=2
KillWait=30
InactiveLimit=0
MinJobAge=300
SchedulerParameters=sched_interval=2
NodeName=granarynode NodeHostname={host} NodeAddr=127.0.0.1 CPUs=2 RealMemory=2000 State=UNKNOWN
PartitionName=granary Nodes=granarynode Default=YES MaxTime=INFINITE State=UP
"""
        with open(self.conf, "w") as out:
            out.write(text)

    def start(self):
        self.ensure_munge()
        self.write_conf()
        for argv in ([program("slurmctld"), "-D", "-i", "-f", self.conf],
                     [program("slurmd"), "-D", "-N", "granarynode", "-f", self.conf]):
            name = os.path.basename(argv[0])
            out = open(os.path.join(self.folder, f"{name}.out"), "w")
            self.daemons.append(subprocess.Popen(argv, env=self.env, stdout=out, stderr=subprocess.STDOUT,
                                                 start_new_session=True))
        def idle():
            for d in self.daemons:
                if d.poll() is not None:
                    raise Failure(f"{d.args[0]} exited with {d.returncode}: {self.tail(d.args[0])}")
            r = subprocess.run([program("sinfo"), "-h", "-N", "-o", "%T"], env=self.env, capture_output=True, text=True)
            return r.returncode == 0 and r.stdout.strip() == "idle"
        wait_for("the node to be idle (sinfo)", idle, 60, 0.5)

    def tail(self, daemon):
        name = os.path.basename(daemon)
        for path in (os.path.join(self.folder, f"{name}.log"), os.path.join(self.folder, f"{name}.out")):
            if os.path.exists(path):
                with open(path) as f:
                    return f.read()[-2000:]
        return ""

    def run(self, *argv):
        return subprocess.run([program(argv[0]), *argv[1:]], env=self.env, capture_output=True, text=True, timeout=60)

    def processes(self):
        """Pids of every process of this cluster: their environment names this slurm.conf."""
        marker = f"SLURM_CONF={self.conf}".encode()
        pids = []
        for entry in os.listdir("/proc"):
            if not entry.isdigit() or int(entry) == os.getpid():
                continue
            try:
                with open(f"/proc/{entry}/environ", "rb") as f:
                    if marker in f.read().split(b"\0"):
                        pids.append(int(entry))
            except OSError:
                pass
        return pids

    def stop(self):
        try:
            self.run("scancel", "--full", "--user", "root")
            wait_for("the cluster's jobs to end", lambda: not self.run("squeue", "-h").stdout.strip(), 40, 0.5)
        except Exception as e:   # a broken cluster still gets its processes ended below
            log(f"cleanup: {e}")
        for d in self.daemons:
            if d.poll() is None:
                d.send_signal(signal.SIGTERM)
        for d in self.daemons:
            try:
                d.wait(15)
            except subprocess.TimeoutExpired:
                d.kill()
                d.wait()
        for pid in self.processes():   # a step or worker that outlived its daemons
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass


def http(method, url, body=None, token=None, content_type="application/json"):
    request = urllib.request.Request(url, data=body.encode() if isinstance(body, str) else body, method=method)
    if token:
        request.add_header("Authorization", f"Bearer {token}")
    if body is not None:
        request.add_header("Content-Type", content_type)
    try:
        with urllib.request.urlopen(request, timeout=30) as response:
            return response.status, json.loads(response.read() or b"null")
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read() or b"null")


def token_in_command_lines(token):
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/cmdline", "rb") as f:
                    if token.encode() in f.read():
                        found.append(int(entry))
            except OSError:
                pass
    return found


def stored_result(db, job_id):
    """The job's stored result without its wall time, and its time series and segregation rows."""
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as c:
        (record,) = c.execute("SELECT result_json FROM results WHERE job_id = ?", (job_id,)).fetchone()
        record = json.loads(record)
        record.pop("wall_seconds", None)
        times = c.execute("SELECT idx, time_s, discharged_kg, inside_kg, particles_inside FROM time_samples"
                          " WHERE job_id = ? ORDER BY idx", (job_id,)).fetchall()
        curve = c.execute("SELECT idx, mass_kg, fines_fraction, fines_ratio, cumulative_mass_ratio"
                          " FROM segregation_samples WHERE job_id = ? ORDER BY idx", (job_id,)).fetchall()
    return record, times, curve


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--server", required=True)
    parser.add_argument("--worker", required=True)
    parser.add_argument("--client", required=True)
    args = parser.parse_args()
    args.server, args.worker, args.client = map(os.path.abspath, (args.server, args.worker, args.client))

    reason = skip_reason()
    if reason:
        print(f"slurm_cluster_test: SKIPPED: Slurm cannot start here: {reason}", flush=True)
        return SKIP

    # Stopped from outside (ctest, Ctrl-C): still end the cluster and remove the folder.
    def interrupted(signum, _frame):
        raise Failure(f"stopped by signal {signum}")
    signal.signal(signal.SIGTERM, interrupted)
    signal.signal(signal.SIGINT, interrupted)

    folder = tempfile.mkdtemp(prefix="granary-slurm-test-")
    cluster = Cluster(folder)
    server = None
    token = secrets.token_hex(16)
    try:
        cluster.start()
        log(f"one-node cluster up ({cluster.conf})")

        db = os.path.join(folder, "granary.db")
        port_file = os.path.join(folder, "port")
        server = subprocess.Popen([args.server, "--db", db, "--port", "0", "--port-file", port_file],
                                  env=dict(os.environ, GRANARY_TOKEN=token),
                                  stdout=open(os.path.join(folder, "server.log"), "w"), stderr=subprocess.STDOUT)
        wait_for("granary-server's port", lambda: os.path.exists(port_file) and open(port_file).read().strip(), 20)
        url = f"http://127.0.0.1:{open(port_file).read().strip()}"

        status, study = http("POST", f"{url}/api/studies?file=slurm-tiny.json", json.dumps(STUDY), token)
        if status != 201:
            raise Failure(f"submitting the study: {status} {study}")
        study_id = study["id"]
        jobs = [j["id"] for j in study["jobs"]]
        log(f"study {study_id}: {len(jobs)} jobs")

        submit_env = dict(cluster.env, GRANARY_TOKEN=token, TMPDIR=os.path.join(folder, "nodetmp"))
        submit = subprocess.run([args.client, "slurm", "submit", str(study_id), "--workers", "3",
                                 "--cpus-per-task", "1", "--time", "10", "--server", url, "--worker", args.worker,
                                 "--checkpoint-every", "2", "--output", os.path.join(folder, "logs", "worker-%A_%a.log")],
                                env=submit_env, cwd=folder, capture_output=True, text=True, timeout=60)
        log(f"granary slurm submit: {submit.stdout.strip()}")
        if submit.returncode != 0:
            raise Failure(f"granary slurm submit exited {submit.returncode}: {submit.stderr}")
        m = re.match(r"Slurm job (\d+):", submit.stdout)
        if not m:
            raise Failure(f"no Slurm job id in {submit.stdout!r}")
        slurm_job = m.group(1)

        def token_check():
            holders = token_in_command_lines(token)
            if holders:
                raise Failure(f"the token is on the command line of processes {holders}")

        # A job in the middle of its discharge, run by an array task.
        def victim():
            token_check()
            for job_id in jobs:
                _, j = http("GET", f"{url}/api/jobs/{job_id}")
                p = j.get("progress") or {}
                if j["state"] == "running" and p.get("phase") == "discharge" and p.get("fraction_done", 0) >= 0.4:
                    attempt = j["attempts"][-1]
                    if attempt.get("slurm") and attempt["slurm"].get("array_task_id") is not None:
                        return job_id, attempt
            return None
        job_id, attempt = wait_for("a job in its discharge in an array task", victim, 120, 0.1)
        task = attempt["slurm"]["array_task_id"]
        log(f"job {job_id} runs in array task {slurm_job}_{task} ({attempt['host']}, {attempt['cpus']} cpu,"
            f" {attempt['memory_bytes']} bytes): scancel {slurm_job}_{task}")
        cancelled_at = time.monotonic()
        r = cluster.run("scancel", f"{slurm_job}_{task}")
        if r.returncode != 0:
            raise Failure(f"scancel: {r.stderr}")

        def released():
            _, j = http("GET", f"{url}/api/jobs/{job_id}")
            first = j["attempts"][0]
            return first["state"] != "running" and j
        j = wait_for(f"job {job_id}'s attempt to end after scancel", released, 30, 0.05)
        log(f"job {job_id} released {time.monotonic() - cancelled_at:.2f} s after scancel: attempt 1 "
            f"{j['attempts'][0]['state']}, checkpoint on the server: {j['checkpoint']}")
        if j["attempts"][0]["state"] != "interrupted":
            raise Failure(f"the cancelled attempt is {j['attempts'][0]['state']}, not interrupted: {j['attempts'][0]}")
        if j["state"] == "queued" and not j["checkpoint"]:
            raise Failure(f"job {job_id} was released without a checkpoint on the server")

        def study_done():
            token_check()
            _, s = http("GET", f"{url}/api/studies/{study_id}")
            return s["counts"]["done"] + s["counts"]["failed"] + s["counts"]["cancelled"] == len(jobs) and s
        s = wait_for("the study to finish", study_done, 150, 0.5)
        if s["counts"]["done"] != len(jobs):
            raise Failure(f"not every job is done: {s['counts']}")
        wait_for("the array's tasks to exit (--once)", lambda: not cluster.run("squeue", "-h").stdout.strip(), 60, 0.5)
        log(f"study done, every array task exited: {s['counts']}")

        # Every job done exactly once.
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as c:
            per_job = dict(c.execute("SELECT job_id, COUNT(*) FROM attempts WHERE state = 'succeeded' GROUP BY job_id"))
            results = c.execute("SELECT COUNT(*) FROM results").fetchone()[0]
            left = c.execute("SELECT COUNT(*) FROM job_checkpoints").fetchone()[0]
        if per_job != {jid: 1 for jid in jobs} or results != len(jobs):
            raise Failure(f"jobs not done exactly once: succeeded attempts {per_job}, {results} results")
        if left != 0:
            raise Failure(f"{left} checkpoints left on the server after every job was done")

        _, j = http("GET", f"{url}/api/jobs/{job_id}")
        first, last = j["attempts"][0], j["attempts"][-1]
        if len(j["attempts"]) != 2 or last["state"] != "succeeded" or not last["resumed_from_checkpoint"]:
            raise Failure(f"job {job_id} was not resumed once from its checkpoint: {j['attempts']}")
        if last["slurm"]["array_task_id"] == task or last["slurm"]["array_job_id"] != int(slurm_job):
            raise Failure(f"job {job_id} was not finished by another task of array {slurm_job}: {last}")
        for a in (first, last):
            if not (a["cpus"] == 1 and a["memory_bytes"] and a["slurm"]["job_id"]):
                raise Failure(f"attempt without its machine: {a}")
        log(f"job {job_id}: interrupted in task {task}, resumed and finished in task "
            f"{last['slurm']['array_task_id']} (Slurm job {last['slurm']['job_id']})")
        shown = subprocess.run([args.client, "job", str(job_id), "--server", url], capture_output=True, text=True)
        if f"slurm {first['slurm']['job_id']} ({slurm_job}_{task})" not in shown.stdout:
            raise Failure(f"granary job does not show the attempt's Slurm ids:\n{shown.stdout}")
        worker_log = open(os.path.join(folder, "logs", f"worker-{slurm_job}_{task}.log")).read()
        for line in ("stop requested", "checkpoint uploaded", "released to the queue", "exiting:"):
            if line not in worker_log:
                raise Failure(f"the cancelled task's log lacks '{line}':\n{worker_log}")

        # The same case without interruption, by a worker outside Slurm, for the reference.
        status, twin_study = http("POST", f"{url}/api/studies?file=slurm-tiny.json", json.dumps(STUDY), token)
        twin = next(t["id"] for t in twin_study["jobs"] if (t["case"], t["replicate"]) == (j["case"], j["replicate"]))
        for t in twin_study["jobs"]:
            if t["id"] != twin:
                http("POST", f"{url}/api/jobs/{t['id']}/cancel", "", token)
        reference = subprocess.run([args.worker, "--server", url, "--once", "--study", str(twin_study["id"]),
                                    "--checkpoint-dir", os.path.join(folder, "reference")],
                                   env=dict(os.environ, GRANARY_TOKEN=token), capture_output=True, text=True, timeout=120)
        if reference.returncode != 0:
            raise Failure(f"the reference worker exited {reference.returncode}: {reference.stderr}")
        resumed, uninterrupted = stored_result(db, job_id), stored_result(db, twin)
        if resumed != uninterrupted:
            raise Failure(f"job {job_id}, resumed in another task, differs from the uninterrupted run (job {twin})")
        log(f"job {job_id} resumed is bit-identical to job {twin} uninterrupted "
            f"({len(resumed[1])} time samples, {len(resumed[2])} segregation samples, flow rate "
            f"{resumed[0].get('flow', {}).get('rate_kg_s', resumed[0].get('flow_rate_kg_s'))})")
        log(f"passed in {time.monotonic() - STARTED:.1f} s")
        return 0
    except Exception as e:   # Failure, or a broken assumption of the test: both are failures with the logs
        message = str(e) if isinstance(e, Failure) else traceback.format_exc()
        print(f"slurm_cluster_test: FAIL: {message}", file=sys.stderr, flush=True)
        for name in ("slurmctld", "slurmd"):
            print(f"--- {name} log tail ---\n{cluster.tail(name)}", file=sys.stderr)
        logs = os.path.join(folder, "logs")
        for name in sorted(os.listdir(logs)) if os.path.isdir(logs) else []:
            print(f"--- {name} ---\n{open(os.path.join(logs, name)).read()[-3000:]}", file=sys.stderr)
        return 1
    finally:
        cluster.stop()
        if server is not None:
            server.terminate()
            try:
                server.wait(15)
            except subprocess.TimeoutExpired:
                server.kill()
        shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
