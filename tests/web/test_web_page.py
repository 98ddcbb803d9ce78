#!/usr/bin/env python3
"""The web page at "/" in a real browser (headless Chromium through chromedriver and selenium).

Starts its own granary-server (loopback, --port 0, a temporary database) and, once the page shows
the queued study, a granary-worker; then checks what a user sees: the study with its progress,
then its matrix, results and plots, a job's time-series plot, a bad measured CSV refused with its
error next to the line it names, a good one listed beside the simulated curves, and cancel/retry
asking for the token. Screenshots (PNG) go to --screenshots.

Never passes without a browser: a missing selenium, chromium or chromedriver is a failure with a
message saying what is missing. Every wait has a deadline.
"""
import argparse
import io
import json
import os
import shutil
import subprocess
import sys
import tarfile
import tempfile
import time
import urllib.error
import urllib.request

TOKEN = "web-page-test-token"

# Two cases (DR 2.16, fines 0.1 and 0.3) of studies/quick.json's materials at 0.5 % of the thesis
# fill in the full-size rig (a few hundred grains each): two species, so a segregation curve,
# and a matrix of two axes; seconds per case.
TINY_STUDY = {
    "format_version": 1,
    "name": "web-tiny",
    "particles": {"fill_mass_kg": 2.28},
    "matrix": {"diameter_ratio": [2.16], "fines_fraction": [0.1, 0.3]},
    "run": {"scale": 0.005, "scale_geometry": False, "max_fill_time_s": 0.3, "max_settle_time_s": 0.2,
            "max_discharge_time_s": 1.5, "jam_time_s": 0.3, "segregation_samples": 8, "seed": 1,
            "replicates": 1, "threads": 2, "vtk_interval_s": 0.5},
}
# Line 3 names a mixture that matches no case (DR 2.5): the server refuses "line 3, column dr",
# quoting the mixture's name, which is markup here and must stay text on the page.
BAD_CSV = ("mixture,dr,fines_fraction,quantity,x,y\n"
           "A,2.16,0.1,fines_ratio,0.2,1.3\n"
           "B<img src=x id=injected>,2.5,0.1,fines_ratio,0.2,1.1\n"
           "A,2.16,0.1,fines_ratio,0.5,0.9\n")
GOOD_CSV = ("mixture,dr,fines_fraction,quantity,x,y\n"
            "A,2.16,0.1,fines_ratio,0.2,1.25\n"
            "A,2.16,0.1,fines_ratio,0.5,0.85\n"
            "A,2.16,0.1,fines_ratio,0.8,0.95\n"
            "B,2.16,0.3,fines_ratio,0.2,1.1\n"
            "B,2.16,0.3,fines_ratio,0.5,0.9\n"
            "B,2.16,0.3,fines_ratio,0.8,1.2\n")


def fail(message):
    print(f"web_page_test: FAIL: {message}", file=sys.stderr, flush=True)
    sys.exit(1)


def log(message):
    print(f"web_page_test: {message}", flush=True)


try:
    from selenium import webdriver
    from selenium.common.exceptions import TimeoutException, WebDriverException
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait
except ImportError as e:
    fail(f"python selenium is missing ({e}); install python3-selenium (scripts/bootstrap.sh), "
         f"interpreter {sys.executable}")


def http(method, url, body=None, content_type=None, token=None):
    data = body.encode() if isinstance(body, str) else body
    req = urllib.request.Request(url, data=data, method=method)
    if content_type:
        req.add_header("Content-Type", content_type)
    if token:
        req.add_header("Authorization", f"Bearer {token}")
    try:
        with urllib.request.urlopen(req, timeout=30) as res:
            return res.status, res.read().decode()
    except urllib.error.HTTPError as e:
        return e.code, e.read().decode()


def wait_for(what, predicate, timeout_s, poll_s=0.25):
    deadline = time.monotonic() + timeout_s
    last_error = None
    while time.monotonic() < deadline:
        try:
            value = predicate()
            if value:
                return value
        except Exception as e:  # the page may be re-rendering; try again until the deadline
            last_error = e
        time.sleep(poll_s)
    fail(f"timed out after {timeout_s} s waiting for {what}" + (f" (last error: {last_error})" if last_error else ""))


class Session:
    def __init__(self, args, work):
        self.args, self.work = args, work
        self.procs = []
        self.shots = args.screenshots
        os.makedirs(self.shots, exist_ok=True)
        for name in os.listdir(self.shots):
            if name.endswith(".png"):
                os.remove(os.path.join(self.shots, name))

    def start_server(self):
        port_file = os.path.join(self.work, "port")
        env = dict(os.environ, GRANARY_TOKEN=TOKEN)
        self.server_log = open(os.path.join(self.work, "server.log"), "w")
        self.procs.append(subprocess.Popen(
            [self.args.server, "--db", os.path.join(self.work, "web.db"), "--host", "127.0.0.1", "--port", "0",
             "--port-file", port_file, "--retry-backoff", "0"],
            env=env, stdout=self.server_log, stderr=subprocess.STDOUT))
        port = wait_for("granary-server's port file", lambda: os.path.exists(port_file) and open(port_file).read().strip(),
                        30)
        self.url = f"http://127.0.0.1:{int(port)}"
        wait_for("granary-server /healthz", lambda: http("GET", self.url + "/healthz")[0] == 200, 30)
        log(f"server at {self.url}")

    def start_worker(self, once=True):
        env = dict(os.environ, GRANARY_TOKEN=TOKEN)
        self.worker_log = open(os.path.join(self.work, "worker.log"), "a")
        self.worker = subprocess.Popen(
            [self.args.worker, "--server", self.url, "--checkpoint-dir", os.path.join(self.work, "ckpt"),
             "--progress-every", "0.5", "--poll", "0.2"] + (["--once"] if once else []),
            env=env, stdout=self.worker_log, stderr=subprocess.STDOUT)
        self.procs.append(self.worker)

    def start_browser(self):
        chromium = self.args.chromium or shutil.which("chromium") or shutil.which("chromium-browser")
        driver = self.args.chromedriver or shutil.which("chromedriver") or "/usr/bin/chromedriver"
        if not chromium or not os.path.exists(chromium):
            fail("no chromium binary (install the Debian package chromium; scripts/bootstrap.sh)")
        if not os.path.exists(driver):
            fail("no chromedriver (install the Debian package chromium-driver; scripts/bootstrap.sh)")
        options = webdriver.ChromeOptions()
        options.binary_location = chromium
        for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                     "--window-size=1360,1000", "--no-first-run", "--disable-extensions",
                     f"--user-data-dir={os.path.join(self.work, 'chromium-profile')}"):
            options.add_argument(flag)
        options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
        try:
            self.browser = webdriver.Chrome(service=Service(driver, log_output=os.path.join(self.work, "chromedriver.log")),
                                            options=options)
        except TypeError:   # older selenium: Service(log_path=...)
            self.browser = webdriver.Chrome(service=Service(driver, log_path=os.path.join(self.work, "chromedriver.log")),
                                            options=options)
        except WebDriverException as e:
            fail(f"chromium did not start through {driver}: {e.msg}")
        self.browser.set_page_load_timeout(30)
        self.browser.set_script_timeout(30)

    def shot(self, name):
        path = os.path.join(self.shots, f"{name}.png")
        self.browser.save_screenshot(path)
        log(f"screenshot {path}")

    def js(self, script, *args):
        return self.browser.execute_script(script, *args)

    def find(self, css):
        return self.browser.find_elements(By.CSS_SELECTOR, css)

    def stop(self):
        if hasattr(self, "browser"):
            try:
                for entry in self.browser.get_log("browser"):
                    if entry.get("level") == "SEVERE":
                        log(f"browser console: {entry.get('message')}")
            except Exception:
                pass
            self.browser.quit()
        for p in reversed(self.procs):
            if p.poll() is None:
                p.terminate()
                try:
                    p.wait(timeout=15)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()


def svg_points(session, css):
    """Points drawn by the first SVG under css: polyline vertices plus markers."""
    return session.js("""
        const svg = document.querySelector(arguments[0]);
        if (!svg) return -1;
        let n = svg.querySelectorAll('circle').length;
        for (const p of svg.querySelectorAll('polyline'))
            n += p.getAttribute('points').trim().split(/\\s+/).filter(Boolean).length;
        return n;""", css)


def click(session, css):
    """Clicks the element css names as it is now (the page re-renders its tables while it polls)."""
    def attempt():
        session.find(css)[0].click()
        return True
    wait_for(f"a clickable {css}", attempt, 10)


def dialog_open(session):
    return session.js("return document.getElementById('token-dialog').open;")


def give_token(session):
    wait_for("the token dialog", lambda: dialog_open(session), 10)
    session.find("#token-input")[0].send_keys(TOKEN)
    click(session, "#token-ok")
    wait_for("the token dialog to close", lambda: not dialog_open(session), 10)


def run(session):
    session.start_server()
    status, body = http("POST", session.url + "/api/studies?file=web-tiny.json", json.dumps(TINY_STUDY),
                        "application/json", TOKEN)
    if status != 201:
        fail(f"submitting the tiny study: {status} {body}")
    study_id = json.loads(body)["id"]

    session.start_browser()
    b = session.browser

    # 1. The studies, before any worker: queued, 0 %; the page needs no token to read.
    b.get(session.url + "/")
    row = f"tr[data-study='{study_id}']"
    wait_for("the study in the list", lambda: session.find(row), 20)
    text = session.find(row)[0].text
    if "web-tiny" not in text or "queued" not in text or "0 %" not in text:
        fail(f"the study's row does not show its name, state and progress: {text!r}")
    if dialog_open(session):
        fail("the page asked for a token just to read")
    session.shot("01-studies-queued")

    # 2. A worker starts: the list updates by itself (no reload) while the study runs.
    session.start_worker()
    started = time.monotonic()

    def shows_progress():
        t = session.find(row)[0].text
        return ("running" in t or "done" in t) and t

    t = wait_for("the study to show it is running", shows_progress, 120)
    log(f"list shows: {t!r}")
    session.shot("02-studies-running")

    # 3. The study page: jobs with phase and progress while running, then results and plots.
    b.get(f"{session.url}/#/study/{study_id}")
    wait_for("the study page", lambda: session.find("#study-head .badge"), 20)
    running = wait_for("a job with a phase and progress", lambda: any(
        r.get_attribute("data-state") in ("running", "done") for r in session.find("#jobs tr[data-job]")), 120)
    session.shot("03-study-running")
    wait_for("the study to finish", lambda: "done" in session.find("#study-head .badge")[0].text, 240, 1.0)
    log(f"study done {time.monotonic() - started:.1f} s after the worker started")
    wait_for("the case table", lambda: len(session.find("#matrix tbody tr[data-case]")) == 2, 20)
    axes = [th.text for th in session.find("#matrix th.axis")]
    if axes != ["diameter_ratio", "fines_fraction"]:
        fail(f"the matrix table's axis columns are {axes}, not one per swept axis")
    case_row = session.find("#matrix tbody tr[data-case]")[0].text
    if "2.16" not in case_row or "0.1" not in case_row:
        fail(f"the first case's row does not show its matrix values: {case_row!r}")
    wait_for("the three server plots to load", lambda: session.js(
        "const imgs = [...document.querySelectorAll('#plots figure[data-plot] img')];"
        "return imgs.length === 3 && imgs.every(i => i.complete && i.naturalWidth > 0);"), 30)
    wait_for("the per-job results", lambda: all("flowed" in r.text or "jammed" in r.text
                                                for r in session.find("#jobs tr[data-job]")), 30)
    if svg_points(session, "#jobs tr[data-job] svg.spark") < 3:
        fail("the jobs table has no segregation curve with points")
    if svg_points(session, "#measured-vs-simulated svg") < 10:
        fail("the simulated-curves plot has no points")
    session.shot("04-study-done")

    # 4. A job: its time-series plot, with points, and its VTK note.
    first_job = session.find("#jobs tr[data-job]")[0].get_attribute("data-job")
    b.get(f"{session.url}/#/job/{first_job}")
    wait_for("the job's time-series plot", lambda: svg_points(session, "#timeseries-plot svg") > 20, 30)
    vtk = wait_for("the job's VTK link", lambda: [a for a in session.find("a#vtk")
                                                   if a.text.startswith("VTK series for ParaView (.tar, ")], 30)[0]
    href = vtk.get_attribute("href")
    if not href.endswith(f"/api/jobs/{first_job}/vtk.tar"):
        fail(f"the VTK link points to {href}")
    with urllib.request.urlopen(href, timeout=30) as res:
        tar_bytes = res.read()
        if res.headers.get("Content-Type") != "application/x-tar":
            fail(f"the VTK series is served as {res.headers.get('Content-Type')}")
    with tarfile.open(fileobj=io.BytesIO(tar_bytes), format=tarfile.USTAR_FORMAT) as tar:
        names = tar.getnames()
    if not any(n.endswith("/run.pvd") for n in names) or not any("/particles_" in n for n in names):
        fail(f"the VTK archive holds {names}")
    session.shot("05-job")

    # 5. Cancel and retry ask for the token (once): a second study stays queued (the --once worker
    #    has exited), so its jobs can be cancelled and retried.
    try:
        session.worker.wait(timeout=60)
    except subprocess.TimeoutExpired:
        fail("granary-worker --once did not exit after the study was done")
    status, body = http("POST", session.url + "/api/studies", json.dumps(dict(TINY_STUDY, name="web-second")),
                        "application/json", TOKEN)
    if status != 201:
        fail(f"submitting the second study: {status} {body}")
    second = json.loads(body)
    b.get(f"{session.url}/#/study/{second['id']}")
    job_row = f"#jobs tr[data-job='{second['jobs'][0]['id']}']"
    wait_for("the second study's jobs", lambda: session.find(job_row + " button[data-action=cancel]"), 20)
    click(session, job_row + " button[data-action=cancel]")
    wait_for("the token dialog on cancel", lambda: dialog_open(session), 10)
    session.shot("06-token-dialog")
    click(session, "#token-cancel")   # declined: nothing changes
    wait_for("the dialog to close", lambda: not dialog_open(session), 10)
    time.sleep(0.5)
    if json.loads(http("GET", f"{session.url}/api/jobs/{second['jobs'][0]['id']}")[1])["state"] != "queued":
        fail("declining the token dialog still changed the job")
    click(session, job_row + " button[data-action=cancel]")
    give_token(session)
    wait_for("the job cancelled", lambda: session.find(job_row)[0].get_attribute("data-state") == "cancelled", 20)
    click(session, job_row + " button[data-action=retry]")
    time.sleep(0.3)
    if dialog_open(session):
        fail("the page asked for the token a second time")
    wait_for("the job queued again", lambda: session.find(job_row)[0].get_attribute("data-state") == "queued", 20)
    http("POST", f"{session.url}/api/studies/{second['id']}/cancel", "{}", "application/json", TOKEN)

    # 6. Measured data on the first study: a bad CSV's error next to the line it names, then a
    #    good one listed and drawn beside the simulated curves.
    b.get(f"{session.url}/#/study/{study_id}")
    wait_for("the measured-data form", lambda: session.find("#measured-text"), 20)
    session.js("document.getElementById('measured-text').value = arguments[0];", BAD_CSV)
    click(session, "#measured-upload")
    wait_for("the upload's error", lambda: session.find("li.csv-error"), 20)
    err = session.find("li.csv-error")[0]
    if err.get_attribute("data-error-line") != "3" or "line 3, column dr" not in err.text:
        fail(f"the error is not at line 3 naming its column: line {err.get_attribute('data-error-line')}, {err.text!r}")
    before = session.js("const e = document.querySelector('li.csv-error').previousElementSibling;"
                        "return [e.getAttribute('data-line'), e.textContent];")
    if before[0] != "3" or not before[1].startswith("B<img src=x id=injected>,2.5"):
        fail(f"the error does not follow the line it names: {before}")
    if "B<img src=x id=injected>" not in err.text or session.js("return document.getElementById('injected') !== null"):
        fail(f"the mixture name in the error was not shown as text: {err.text!r}")
    session.js("document.getElementById('measured').scrollIntoView();")
    session.shot("07-measured-bad")
    status, _ = http("GET", f"{session.url}/api/studies/{study_id}/measured")
    if status != 404:
        fail(f"the refused upload was stored (GET measured: {status})")

    session.js("document.getElementById('measured-text').value = arguments[0];", GOOD_CSV)
    click(session, "#measured-upload")
    wait_for("the upload accepted", lambda: session.find("#measured-feedback .ok-box"), 20)
    wait_for("the measured mixtures listed", lambda: len(session.find("#measured-mixtures tbody tr")) == 2, 20)
    wait_for("the measured points beside the simulated curves",
             lambda: session.js("return document.querySelectorAll('#measured-vs-simulated svg circle').length") == 6, 20)
    session.js("document.getElementById('plots').scrollIntoView();")
    session.shot("08-measured-good")

    # 7. A diagnosis against those data, started from the page (a worker runs its jobs): its
    #    stages while it runs, then its report with measured vs simulated and residual plots.
    session.start_worker(once=False)
    options = {"candidates": ["pair_rolling"], "baseline_replicates": 2, "fit_replicates": 1,
               "probes_per_parameter": 1, "refine_steps": 0}
    session.js("document.getElementById('diagnosis-options').value = arguments[0];", json.dumps(options))
    click(session, "#diagnose")
    wait_for("the diagnosis page", lambda: "#/diagnosis/" in b.current_url and session.find("#diagnosis-head .badge"), 20)
    stages = set()

    def diagnosis_done():
        head = session.find("#diagnosis-head")[0].text
        stages.add(head.split("stage ", 1)[1].split(":", 1)[0] if "stage " in head else "")
        status = session.find("#diagnosis-head .badge")[0].text
        if status in ("failed", "cancelled"):
            fail(f"the diagnosis ended {status}: {head!r}")
        return status == "done"

    wait_for("the diagnosis to finish", diagnosis_done, 300, 0.5)
    log(f"diagnosis stages seen: {sorted(stages)}")
    if len(stages - {"", "–"}) < 1:
        fail(f"the diagnosis page showed no stage while it ran: {stages}")
    wait_for("the diagnosis report's plots", lambda: session.js(
        "return [...document.querySelectorAll('#diagnosis-report svg.chart')].filter("
        "s => s.querySelectorAll('circle').length > 0).length") >= 4, 20)
    if "Verdict" not in session.find("#diagnosis-report")[0].text:
        fail("the diagnosis report shows no verdict")
    session.shot("09-diagnosis")
    log("all checks passed")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--server", required=True)
    parser.add_argument("--worker", required=True)
    parser.add_argument("--screenshots", required=True)
    parser.add_argument("--chromium")
    parser.add_argument("--chromedriver")
    args = parser.parse_args()
    for path in (args.server, args.worker):
        if not os.access(path, os.X_OK):
            fail(f"{path} is not an executable; build granary-server and granary-worker first")
    with tempfile.TemporaryDirectory(prefix="granary-web-") as work:
        session = Session(args, work)
        try:
            run(session)
        except SystemExit:
            for name in ("server.log", "worker.log"):
                path = os.path.join(work, name)
                if os.path.exists(path):
                    print(f"--- {name}\n{open(path).read()[-3000:]}", file=sys.stderr)
            raise
        except (TimeoutException, WebDriverException) as e:
            fail(f"browser: {e}")
        finally:
            session.stop()


if __name__ == "__main__":
    main()
