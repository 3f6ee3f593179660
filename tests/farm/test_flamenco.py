# SPDX-License-Identifier: GPL-3.0-or-later
"""The Flamenco job type farm/flamenco/skinkit_bake.js on a real Flamenco
Manager and Worker, both on 127.0.0.1 (configs, SQLite database and shared
storage in a temporary folder, no discovery).

usage: python3 tests/farm/test_flamenco.py [BUILD_DIR]  (ctest -L farm runs it)
The binaries (flamenco-manager, flamenco-worker) are looked for in
$SKINKIT_FLAMENCO_DIR, default ../shared/tools/flamenco next to the repository
root, in that folder or a version folder inside it; without them the test is
skipped (exit 77, the reason printed). BLENDER picks the Blender the worker
runs (default: blender).

Checks: the job type as the Manager serves it against the Manager's own
OpenAPI rules; jobs it refuses, with its messages; a job submitted by
Flamenco's own Blender add-on (served by the Manager; run in official Blender
as a module where build/bpy has one, else that job goes through the REST API
too) and what its panel evaluated; two-way variables in the stored jobs;
merged caches of three objects byte-identical to a single-process bake (PC2,
and MDD with subdivision, of a 30 fps shot); a failing chunk (a missing
object) fails the job with SkinKit's message in its task log and leaves no
merged file; a chunk that cannot write its file fails its job, and requeueing
the job reruns only that chunk and the merge. The Manager and Worker are
stopped by their process ids whatever happens."""

import filecmp
import glob
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request
import zipfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.realpath(os.path.dirname(os.path.dirname(HERE)))
FIXTURES = os.path.join(ROOT, "blend_fixtures")
JOB_TYPE_JS = os.path.join(ROOT, "farm", "flamenco", "skinkit_bake.js")
BLENDER = os.environ.get("BLENDER", "blender")
SKIP = 77
JOB_TIMEOUT = 300   # seconds a job may take before the test gives up on it
TEST_TIMEOUT = 700  # seconds for the whole test (ctest's TIMEOUT is 900)
START_TIMEOUT = 60  # seconds for the Manager to answer and the Worker to wake


T0 = time.monotonic()


def say(text):
    print("farm [%5.1f s]: %s" % (time.monotonic() - T0, text), flush=True)


def find_binaries():
    base = os.environ.get("SKINKIT_FLAMENCO_DIR") or os.path.join(ROOT, "..", "shared", "tools",
                                                                  "flamenco")
    candidates = [base] + sorted(glob.glob(os.path.join(base, "*")), reverse=True)
    for d in candidates:
        m, w = os.path.join(d, "flamenco-manager"), os.path.join(d, "flamenco-worker")
        if os.access(m, os.X_OK) and os.access(w, os.X_OK):
            return m, w
    return None, "no flamenco-manager and flamenco-worker in %s or a folder in it " \
                 "(set SKINKIT_FLAMENCO_DIR)" % os.path.abspath(base)


def free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Farm:
    """A Manager and one Worker started in folder; stop() ends both by pid."""

    def __init__(self, folder, manager_bin, worker_bin):
        self.folder = folder
        self.port = free_port()
        self.url = "http://127.0.0.1:%d" % self.port
        self.procs = []
        self.shared = os.path.join(folder, "shared")  # the Manager's shared storage
        self.shots = os.path.join(self.shared, "shots")
        os.makedirs(self.shots)
        mdir = os.path.join(folder, "manager")
        os.makedirs(os.path.join(mdir, "scripts"))
        # Custom job types are read from scripts/ next to the executable itself.
        self.manager_bin = os.path.join(mdir, "flamenco-manager")
        shutil.copy(manager_bin, self.manager_bin)
        shutil.copy(JOB_TYPE_JS, os.path.join(mdir, "scripts", "skinkit_bake.js"))
        self.manager_dir = mdir
        self.worker_bin = worker_bin
        self.worker_dir = os.path.join(folder, "worker")
        os.makedirs(os.path.join(self.worker_dir, "home"))

    def write_configs(self):
        def values(linux, windows, darwin):
            return "\n".join("        - {audience: all, platform: %s, value: %s}" % (p, json.dumps(v))
                             for p, v in (("linux", linux), ("windows", windows),
                                          ("darwin", darwin)))
        with open(os.path.join(self.manager_dir, "flamenco-manager.yaml"), "w") as f:
            f.write("""_meta:
  version: 3
manager_name: skinkit-farm-test
database: flamenco-manager.sqlite
listen: 127.0.0.1:%d
autodiscoverable: false
local_manager_storage_path: %s
shared_storage_path: %s
shaman:
  enabled: false
task_timeout: 10m0s
worker_timeout: 1m0s
variables:
  blender:
    values:
    - {audience: all, platform: linux, value: %s}
  blenderArgs:
    values:
    - {audience: all, platform: all, value: -b -y}
  skinkit:
    is_twoway: true
    values:
%s
  shots:
    is_twoway: true
    values:
%s
""" % (self.port, json.dumps(os.path.join(self.manager_dir, "storage")), json.dumps(self.shared),
                json.dumps(BLENDER),
                values(ROOT, "S:\\skinkit", "/Volumes/farm/skinkit"),
                values(self.shots, "S:\\shots", "/Volumes/farm/shots")))
        with open(os.path.join(self.worker_dir, "flamenco-worker.yaml"), "w") as f:
            f.write("manager_url: %s\nworker_name: skinkit-test-worker\n"
                    "task_types: [blender, misc]\n" % self.url)

    def start_manager(self):
        self.write_configs()
        self.manager_log = open(os.path.join(self.folder, "manager.log"), "wb")
        self.procs.append(subprocess.Popen([self.manager_bin], cwd=self.manager_dir,
                                           stdout=self.manager_log, stderr=subprocess.STDOUT,
                                           stdin=subprocess.DEVNULL, start_new_session=True))
        deadline = time.monotonic() + START_TIMEOUT
        while True:
            try:
                version = self.get("/api/v3/version")
                break
            except OSError:
                if time.monotonic() > deadline or self.procs[0].poll() is not None:
                    raise AssertionError("the Manager did not answer on %s (%s)"
                                         % (self.url, self.manager_log.name))
                time.sleep(0.3)
        say("Manager %s on %s (pid %d)" % (version["shortversion"], self.url,
                                                    self.procs[0].pid))

    def start_worker(self):
        deadline = time.monotonic() + START_TIMEOUT
        env = dict(os.environ, FLAMENCO_HOME=os.path.join(self.worker_dir, "home"))
        self.worker_log = open(os.path.join(self.folder, "worker.log"), "wb")
        self.procs.append(subprocess.Popen([self.worker_bin], cwd=self.worker_dir, env=env,
                                           stdout=self.worker_log, stderr=subprocess.STDOUT,
                                           stdin=subprocess.DEVNULL, start_new_session=True))
        while True:
            workers = self.get("/api/v3/worker-mgt/workers")["workers"]
            if any(w["status"] == "awake" for w in workers):
                break
            if time.monotonic() > deadline or self.procs[1].poll() is not None:
                raise AssertionError("the Worker did not wake (%s)" % self.worker_log.name)
            time.sleep(0.5)
        say("Worker awake (pid %d)" % self.procs[1].pid)

    def stop(self):
        """SIGTERM to each process started here (and its process group: the
        Blender a task runs), SIGKILL after 15 s."""
        for p in reversed(self.procs):
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGTERM)
                except ProcessLookupError:
                    pass
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(timeout=15)
            say("stopped pid %d (exit %s)" % (p.pid, p.returncode))
        self.procs = []

    def request(self, method, path, body=None):
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(self.url + path, data=data, method=method,
                                     headers={"Content-Type": "application/json"})
        with urllib.request.urlopen(req, timeout=30) as r:
            text = r.read().decode()
            return json.loads(text) if text.strip() and \
                r.headers.get_content_type() == "application/json" else text

    def get(self, path):
        return self.request("GET", path)

    def submit(self, name, settings, etag, priority):
        job = {"name": name, "type": "skinkit-bake", "type_etag": etag, "priority": priority,
               "submitter_platform": "linux", "settings": settings}
        return self.request("POST", "/api/v3/jobs", job)

    def wait(self, job_id, statuses):
        deadline = min(time.monotonic() + JOB_TIMEOUT, T0 + TEST_TIMEOUT)
        while True:
            job = self.get("/api/v3/jobs/%s" % job_id)
            if job["status"] in statuses:
                return job
            if time.monotonic() > deadline:
                raise AssertionError("job %s still %s, giving up" % (job_id, job["status"]))
            if any(p.poll() is not None for p in self.procs):
                raise AssertionError("the Manager or the Worker exited")
            time.sleep(0.5)

    def tasks(self, job_id):
        return {t["name"]: t for t in self.get("/api/v3/jobs/%s/tasks" % job_id)["tasks"]}

    def log(self, task_id):
        # The whole log: the tail is only the last lines.
        info = self.get("/api/v3/tasks/%s/log" % task_id)
        with urllib.request.urlopen(self.url + info["url"], timeout=30) as r:
            return r.read().decode(errors="replace")


def check_job_type(farm, job_type):
    """The job type against the Manager's own OpenAPI schema for job settings
    (types, subtypes, visibility, choices) and the rules its Blender add-on
    applies (choices only on strings, a default among the choices, eval info
    shape)."""
    spec = farm.get("/api/v3/openapi3.json")["components"]["schemas"]
    types = set(spec["AvailableJobSettingType"]["enum"])
    subtypes = set(spec["AvailableJobSettingSubtype"]["enum"])
    visible = set(spec["AvailableJobSettingVisibility"]["enum"])
    known = set(spec["AvailableJobSetting"]["properties"])
    keys = [s["key"] for s in job_type["settings"]]
    assert len(keys) == len(set(keys)), keys
    assert job_type["label"] == "SkinKit Bake"
    python_type = {"string": str, "int32": int, "float": (int, float), "bool": bool}
    for s in job_type["settings"]:
        extra = set(s) - known
        assert not extra, "%s: not settings fields in Flamenco: %s" % (s["key"], extra)
        assert s["type"] in types, s
        assert s.get("subtype", "file_path") in subtypes, s
        assert s.get("visible", "visible") in visible, s
        if "choices" in s:
            assert s["type"] == "string" and s["choices"], s
            assert s.get("default") in s["choices"], s
        if "default" in s:
            assert isinstance(s["default"], python_type[s["type"]]), s
        if "evalInfo" in s:
            assert set(s["evalInfo"]) == {"showLinkButton", "description"}, s
            assert "eval" in s, s
        if s.get("eval"):
            compile(s["eval"], s["key"], "eval")  # the add-on eval()s it in Blender's Python
    assert {"objects", "frames", "chunks", "format", "output_dir", "skinkit", "blendfile"} <= \
        set(keys), keys


def check_refusals(farm, etag):
    """POST /api/v3/jobs/check compiles a job without queueing it: settings
    with a default may be left out; the job type's refusals come back as
    HTTP 400 with its message."""
    def check(changes, drop=()):
        body = {"name": "check", "type": "skinkit-bake", "type_etag": etag, "priority": 50,
                "submitter_platform": "linux",
                "settings": {"blendfile": os.path.join(farm.shots, "shot.blend"),
                             "objects": "Tube", "frames": "1-24",
                             "output_dir": os.path.join(farm.shots, "check")}}
        body["settings"].update(changes)
        for k in drop:
            del body["settings"][k]
        try:
            farm.request("POST", "/api/v3/jobs/check", body)
            return 204, ""
        except urllib.error.HTTPError as e:
            return e.code, json.loads(e.read().decode())["message"]
    def refused(changes, message, drop=()):
        code, text = check(changes, drop)
        # The Manager adds where in the script it was thrown.
        assert code == 400 and text.startswith(message + " at "), (changes, code, text)
    assert check({}) == (204, ""), check({})
    refused({"frames": "1-10,20-30"}, 'frames: expected a range A-B, got "1-10,20-30"')
    refused({"method": "XYZ"}, 'method: one of OBJECT, LBS, DQS, BLEND, COR, not "XYZ"')
    refused({"objects": " , "}, "objects: give at least one mesh")
    refused({"objects": "Tube,Tube"}, 'objects: "Tube" and "Tube" would both be cached as Tube')
    refused({"objects": "A.1, A_1"}, 'objects: "A.1" and "A_1" would both be cached as A_1')
    refused({}, "output_dir: this setting is required", drop=["output_dir"])


def addon_python(build):
    """The Python of a Blender-as-a-module environment in build/bpy/VERSION
    (scripts/setup.sh --with-bpy): official Blender, with the urllib3 the
    Flamenco add-on needs (Debian's Blender 3.4 has none); None if none."""
    for d in sorted(glob.glob(os.path.join(os.path.abspath(build), "bpy", "*"))):
        python = os.path.join(d, "bin", "python")
        if os.access(python, os.X_OK) and not os.path.exists(os.path.join(d, "SKIPPED")):
            return python
    return None


def submit_with_addon(farm, python, shot, name, chunks, objects):
    """The Flamenco add-on the Manager serves, in official Blender, submits
    the job (tests/farm/submit_with_addon.py); returns the job."""
    home = os.path.join(farm.folder, "addon-home")
    scripts = os.path.join(home, "scripts")
    with urllib.request.urlopen(farm.url + "/flamenco-addon.zip", timeout=30) as r:
        with open(os.path.join(farm.folder, "flamenco-addon.zip"), "wb") as f:
            f.write(r.read())
    with zipfile.ZipFile(os.path.join(farm.folder, "flamenco-addon.zip")) as z:
        z.extractall(os.path.join(scripts, "addons"))
    env = dict(os.environ, HOME=home, BLENDER_USER_SCRIPTS=scripts,
               BLENDER_USER_RESOURCES=os.path.join(home, "resources"))
    r = subprocess.run([python, os.path.join(ROOT, "tests", "blender", "bpy_runner.py"),
                        "--file", shot, os.path.join(HERE, "submit_with_addon.py"), "--",
                        farm.url, name, str(chunks)] + objects,
                       capture_output=True, text=True, timeout=300, env=env)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    panel = json.loads(out.split("panel settings: ", 1)[1].split("\n", 1)[0])
    job_id = out.split("submitted job ", 1)[1].split()[0]
    return farm.get("/api/v3/jobs/%s" % job_id), panel


def single_process_bake(shot, out_dir, fmt, objects, subdivide):
    os.makedirs(out_dir, exist_ok=True)
    cmd = [os.path.join(ROOT, "scripts", "skinkit-bake"), shot, "--frames", "1-24",
           "--format", fmt, "--out", os.path.join(out_dir, "{blend}_{object}.{ext}")]
    for o in objects:
        cmd += ["--object", o]
    if subdivide:
        cmd += ["--subdivide", str(subdivide)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr


def settings(farm, fmt, out_dir, objects, chunks, subdivide=0):
    return {"blendfile": os.path.join(farm.shots, "shot.blend"), "objects": ",".join(objects),
            "frames": "1-24", "chunks": chunks, "method": "OBJECT", "format": fmt,
            "subdivide": subdivide, "output_dir": out_dir, "skinkit": "{skinkit}"}


def run(farm):
    shot = os.path.join(farm.shots, "shot.blend")
    r = subprocess.run([BLENDER, "-b", os.path.join(FIXTURES, "01_bend_tube.blend"),
                        "--factory-startup", "-noaudio", "--python-exit-code", "1",
                        "--python", os.path.join(HERE, "make_shot.py"), "--", shot],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    objects = ["Tube", "Fore arm.L", "Messy"]
    files = ["shot_Tube", "shot_Fore_arm_L", "shot_Messy"]

    farm.start_manager()
    types = {t["name"]: t for t in farm.get("/api/v3/jobs/types")["job_types"]}
    assert "skinkit-bake" in types, sorted(types)
    check_job_type(farm, types["skinkit-bake"])
    etag = types["skinkit-bake"]["etag"]
    check_refusals(farm, etag)

    # Three jobs, submitted before the Worker starts so that it never waits
    # for work (an idle Worker asks again only after 20 s); the priorities
    # give the order.
    # a. MDD with subdivision, three objects, two chunks; chunk 2 cannot
    #    write its file (a folder is in the way).
    out_mdd = os.path.join(farm.shots, "caches-mdd")
    blocker = os.path.join(out_mdd, "shot_Messy.mdd.chunk-002-of-002")
    os.makedirs(os.path.join(blocker, "in-the-way"))
    mdd = farm.submit("mdd", settings(farm, "mdd", out_mdd, objects, 2, subdivide=1), etag, 60)
    # b. PC2, three objects, three chunks, submitted by Flamenco's add-on
    #    (its eval settings: the selected meshes, the scene's frames, caches/
    #    next to the .blend) where a Blender with urllib3 is there.
    out_pc2 = os.path.join(farm.shots, "caches")
    python = addon_python(os.getcwd() if len(sys.argv) < 2 else sys.argv[1])
    if python:
        pc2, panel = submit_with_addon(farm, python, shot, "pc2", 3, objects)
        assert sorted(panel["objects"].split(",")) == sorted(objects), panel
        assert panel["frames"] == "1-24" and panel["skinkit"] == "{skinkit}", panel
        assert panel["output_dir"] == out_pc2, panel
        assert (panel["method"], panel["format"], panel["chunks"], panel["subdivide"]) == \
            ("OBJECT", "pc2", 4, 0), panel
        assert sorted(pc2["settings"]["objects"].split(",")) == sorted(objects), pc2
        say("PC2 job submitted by the Flamenco add-on in Blender %s" % python.split(os.sep)[-3])
    else:
        say("the Flamenco add-on's submission is not checked: no Blender as a module in "
            "build/bpy (scripts/setup.sh --with-bpy)")
        pc2 = farm.submit("pc2", settings(farm, "pc2", out_pc2, objects, 3), etag, 50)
    assert pc2["priority"] == 50, pc2
    # c. No object of that name.
    out_missing = os.path.join(farm.shots, "caches-missing")
    missing = farm.submit("missing", settings(farm, "pc2", out_missing, ["Tube", "Nobody"], 2),
                          etag, 40)
    # Two-way variables: the Manager stores the paths under them, for any platform.
    assert pc2["settings"]["blendfile"] == "{shots}/shot.blend", pc2["settings"]
    assert pc2["settings"]["output_dir"] == "{shots}/caches", pc2["settings"]
    assert pc2["settings"]["frames"] == "1-24", pc2["settings"]
    assert pc2["settings"]["skinkit"] == "{skinkit}", pc2["settings"]
    tasks = farm.tasks(pc2["id"])
    assert sorted(tasks) == ["bake-chunk-1-of-3", "bake-chunk-2-of-3", "bake-chunk-3-of-3",
                             "merge"], sorted(tasks)
    assert {t["task_type"] for t in tasks.values()} == {"blender"}, tasks
    farm.start_worker()
    # The single-process bakes to compare with, while the Worker works.
    ref = os.path.join(farm.folder, "reference")
    single_process_bake(shot, os.path.join(ref, "pc2"), "pc2", objects, 0)
    single_process_bake(shot, os.path.join(ref, "mdd"), "mdd", objects, 1)
    say("single-process bakes done")

    # a. The failed chunk fails the job, the merge does not run. Requeueing
    # the job (what "Requeue" in the web interface does) reruns only the
    # failed and cancelled tasks.
    done = farm.wait(mdd["id"], {"completed", "failed"})
    assert done["status"] == "failed", done
    tasks = farm.tasks(mdd["id"])
    assert tasks["bake-chunk-2-of-2"]["status"] == "failed", tasks
    assert tasks["merge"]["status"] != "completed", tasks
    before = [n for n, t in tasks.items() if t["status"] == "completed"]
    log = farm.log(tasks["bake-chunk-2-of-2"]["id"])
    assert "skinkit-bake: [Errno 21] Is a directory: " in log and \
        "-> '%s'" % blocker in log, log
    assert not glob.glob(os.path.join(out_mdd, "*.part*")), os.listdir(out_mdd)
    assert not glob.glob(os.path.join(out_mdd, "*.mdd")), os.listdir(out_mdd)
    shutil.rmtree(blocker)
    farm.request("POST", "/api/v3/jobs/%s/setstatus" % mdd["id"],
                 {"status": "requeueing", "reason": "blocker removed"})
    say("MDD job failed on chunk 2 (%s completed before it), requeued"
          % (", ".join(sorted(before)) or "nothing"))

    # b. Merged caches byte-identical to one process's.
    done = farm.wait(pc2["id"], {"completed", "failed"})
    assert done["status"] == "completed", done
    for f in files:
        assert filecmp.cmp(os.path.join(ref, "pc2", f + ".pc2"),
                           os.path.join(out_pc2, f + ".pc2"), shallow=False), f
    assert sorted(os.listdir(out_pc2)) == sorted(f + ".pc2" for f in files), os.listdir(out_pc2)
    log = farm.log(farm.tasks(pc2["id"])["bake-chunk-2-of-3"]["id"])
    assert "skinkit-bake: Tube frames 9-16 ->" in log, log
    say("PC2 job completed, caches identical to one process")

    # c. The job fails with SkinKit's message in the task log, no merged file.
    done = farm.wait(missing["id"], {"completed", "failed"})
    assert done["status"] == "failed", done
    tasks = farm.tasks(missing["id"])
    failed = [t for t in tasks.values() if t["status"] == "failed"]
    assert len(failed) == 1, {n: t["status"] for n, t in tasks.items()}
    log = farm.log(failed[0]["id"])
    assert "skinkit-bake: no object named 'Nobody'" in log, log
    assert tasks["merge"]["status"] != "completed", tasks["merge"]
    assert not glob.glob(os.path.join(out_missing, "*.pc2")), os.listdir(out_missing)
    activity = farm.get("/api/v3/tasks/%s" % failed[0]["id"])["activity"]
    say("missing object failed the job (task activity: %r)" % activity)

    # a, after the requeue: every chunk ran to completion once, the merge
    # joined the three objects, caches identical to one process's.
    done = farm.wait(mdd["id"], {"completed", "failed"})
    assert done["status"] == "completed", done
    tasks = farm.tasks(mdd["id"])
    for i, frames in ((1, "1-12"), (2, "13-24")):
        name = "bake-chunk-%d-of-2" % i
        log = farm.log(tasks[name]["id"])
        # A chunk completed before the failure is not run again.
        assert log.count("skinkit-bake: Messy frames %s ->" % frames) == 1, (name, log)
    assert farm.log(tasks["merge"]["id"]).count("skinkit-bake: merged 2 chunks") == 3
    for f in files:
        assert filecmp.cmp(os.path.join(ref, "mdd", f + ".mdd"),
                           os.path.join(out_mdd, f + ".mdd"), shallow=False), f
    # Subdivided: beside each cache, the refined mesh that plays it.
    assert sorted(os.listdir(out_mdd)) == sorted(
        [f + ".mdd" for f in files] + [f + ".subdivided.blend" for f in files]), os.listdir(out_mdd)
    say("MDD job completed after the requeue, caches identical to one process")


def main():
    manager_bin, worker_bin = find_binaries()
    if manager_bin is None:
        print("farm test skipped: %s" % worker_bin)  # ctest: SKIP_RETURN_CODE
        return SKIP
    folder = os.path.realpath(tempfile.mkdtemp(prefix="skinkit-farm-"))
    # Flamenco matches two-way variables by string prefix: neither the
    # checkout nor the shot folder may start with the other.
    if folder.startswith(ROOT) or ROOT.startswith(folder):
        shutil.rmtree(folder)
        print("farm test: the temporary folder %s and the checkout %s start alike; set TMPDIR"
              % (folder, ROOT))
        return 1
    farm = Farm(folder, manager_bin, worker_bin)
    # A SIGTERM (ctest's timeout, Ctrl-C's cousin) still stops the farm below.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit("farm test: terminated"))
    ok = False
    try:
        run(farm)
        ok = True
    finally:
        farm.stop()
        if ok and not os.environ.get("SKINKIT_FARM_KEEP"):
            shutil.rmtree(folder, ignore_errors=True)
        else:
            say("logs and files kept in %s" % folder)
    return 0


if __name__ == "__main__":
    sys.exit(main())
