#!/usr/bin/env python3
"""The hostile sweep: the tool tried as an unlucky user and as an attacker would, class by class.

Every case runs `ftnav` in a fresh directory and checks the promise of docs/outputs.md and
docs/reliability.md for it:

  bad input      exit 2, one line `error: <source>: <field>: <problem>` naming what it must,
                 nothing written (the --out directory not made, no temporary file);
  failed I/O     exit 1, one line, no temporary file;
  a run          exit 0, summary.json consistent (max_speed finite unless diverged, with a reason;
                 stdout's result line agreeing), `ftnav verify` exit 0 or 3 (never 2);
  interrupted    exit 130 / 143 with `"interrupted": true`, or 0 when it finished first; no
                 temporary file; verify reads the directory;
  two writers    each exits 0 or 1 (`in use by another run`), the directory verifies;
  tampered run   verify exit 2 (not a finished run, malformed) or 3 (a promise broken), never 0;
  determinism    1 and 2 threads: byte-identical data files.

    hostile.py FTNAV_EXE            run every case; exit 1 if any misbehaves, listing them
    hostile.py FTNAV_EXE --table    also print the Markdown table of classes and counts
                                    (docs/reliability.md, "The hostile sweep")
    hostile.py FTNAV_EXE --only CLASS ...

Cases that set a resource limit (ulimit -v), and the R = 1e6 case (1.6e6 fence agents, 1.4 GB,
over two minutes under ASan), are left out with --no-limits (sanitizer builds; the Release sweep
runs them).
"""

import argparse
import hashlib
import json
import math
import os
import re
import signal
import subprocess
import sys
import tempfile
import time

BASE = {
    "name": "base", "R": 12, "dt": 0.01, "t_end": 0.5, "controller": "lbf",
    "agents": [{"start": [-6, 0.3], "goal": [6, -0.2]}, {"start": [0.4, -6], "goal": [-0.3, 6]},
               {"start": [5, 4], "goal": [-4, -5]}, {"start": [-4.5, -4], "goal": [4, 5.5]}],
}
BASE_TEXT = json.dumps(BASE, indent=1)
DATA_FILES = ("scenario.json", "trajectory.csv", "distances.csv")


class Case:
    def __init__(self, cls, name, run):
        self.cls, self.name, self.run = cls, name, run


class Ctx:
    """One case's directory and the tool."""

    def __init__(self, exe, work):
        self.exe, self.work = exe, work

    def path(self, *p):
        return os.path.join(self.work, *p)

    def write(self, name, data):
        mode = "wb" if isinstance(data, bytes) else "w"
        with open(self.path(name), mode) as f:
            f.write(data)
        return name

    def ftnav(self, args, timeout=60, shell_prefix=None):
        if shell_prefix:
            cmd = ["/bin/sh", "-c", shell_prefix + ' exec "$0" "$@"', self.exe] + args
        else:
            cmd = [self.exe] + args
        p = subprocess.run(cmd, cwd=self.work, capture_output=True, timeout=timeout)
        return p.returncode, p.stdout.decode(errors="replace"), p.stderr.decode(errors="replace")

    def temporaries(self):
        found = []
        for root, _, files in os.walk(self.work):
            found += [os.path.join(root, f) for f in files if f.endswith(".tmp")]
        return found


def fail(msg):
    raise AssertionError(msg)


def one_line(err):
    lines = [l for l in err.splitlines() if l.strip()]
    if len(lines) != 1:
        fail("expected one line on stderr, got %d: %r" % (len(lines), err[:400]))
    return lines[0]


def expect_bad_input(ctx, args, *needles, code=2):
    rc, out, err = ctx.ftnav(args)
    if rc != code:
        fail("exit %d, expected %d; stderr %r" % (rc, code, err[:300]))
    line = one_line(err)
    if not line.startswith("error: "):
        fail("the line does not start with 'error: ': %r" % line)
    for n in needles:
        if n not in line:
            fail("the line does not name %r: %r" % (n, line))
    if os.path.exists(ctx.path("o")):
        fail("the --out directory was made")
    if ctx.temporaries():
        fail("temporary files left: %s" % ctx.temporaries())


def summary_of(ctx, out="o"):
    with open(ctx.path(out, "summary.json")) as f:
        return json.load(f)


def expect_run(ctx, args, verify=True, timeout=60):
    rc, out, err = ctx.ftnav(args + ["--out", "o"], timeout=timeout)
    if rc != 0:
        fail("exit %d: %r" % (rc, err[:300]))
    s = summary_of(ctx)
    if s.get("diverged"):
        if not s.get("divergence_reason"):
            fail("diverged without a reason")
    elif not (isinstance(s.get("max_speed"), (int, float)) and math.isfinite(s["max_speed"])):
        fail("max_speed %r without divergence" % s.get("max_speed"))
    # the result line (without --quiet) agrees with summary.json
    m = re.search(r"max speed (\S+) m/s", out)
    if m and not s.get("diverged"):
        shown = float(m.group(1))
        if not (math.isfinite(shown) and abs(shown - s["max_speed"]) <= 1e-5 * max(1.0, abs(s["max_speed"]))):
            fail("stdout's max speed %s, summary.json's %r" % (m.group(1), s["max_speed"]))
    if ctx.temporaries():
        fail("temporary files left: %s" % ctx.temporaries())
    if verify:
        vrc, vout, verr = ctx.ftnav(["verify", "o"], timeout=timeout)
        if vrc not in (0, 3):
            fail("verify exit %d on a finished run: %r" % (vrc, verr[:300]))
    return s


def base(ctx, **changes):
    doc = json.loads(BASE_TEXT)
    doc.update(changes)
    return ctx.write("base.json", json.dumps(doc))


# ---------------------------------------------------------------- the classes

def malformed_json():
    cases = []
    for k in range(1, 11):
        cut = len(BASE_TEXT) * k // 11
        cases.append(Case("malformed JSON", "cut at byte %d" % cut,
                          lambda c, cut=cut: expect_bad_input(c, ["run", c.write("s.json", BASE_TEXT[:cut]), "--out", "o"],
                                                              "s.json", "malformed JSON")))
    tails = {"trailing x": BASE_TEXT + "x", "a second document": BASE_TEXT + "{}", "a trailing comma": BASE_TEXT + ",",
             "empty": "", "whitespace only": " \n\t ", "a bare number": "5", "an array": "[1, 2]", "null": "null",
             "deep nesting": "[" * 100000 + "]" * 100000, "a number beyond double": BASE_TEXT.replace('"R": 12', '"R": 1e400'),
             "a comment": "// c\n" + BASE_TEXT, "single quotes": BASE_TEXT.replace('"', "'")}
    for name, text in tails.items():
        cases.append(Case("malformed JSON", name,
                          lambda c, text=text: expect_bad_input(c, ["run", c.write("s.json", text), "--out", "o"], "s.json")))
    binary = {"a NUL then garbage": BASE_TEXT.encode() + b"\0garbage", "a NUL inside": b'{"R"\0: 12}',
              "invalid UTF-8 in a string": BASE_TEXT.replace('"base"', '"ba\xffse"').encode("latin-1"),
              "random bytes": bytes(range(256)) * 4}
    for name, data in binary.items():
        cases.append(Case("malformed JSON", name,
                          lambda c, data=data: expect_bad_input(c, ["run", c.write("s.json", data), "--out", "o"], "s.json")))
    # a UTF-8 byte-order mark is skipped (RFC 8259 lets a parser ignore it): the document runs
    cases.append(Case("malformed JSON", "a byte-order mark (accepted)",
                      lambda c: expect_run(c, ["run", c.write("s.json", b"\xef\xbb\xbf" + BASE_TEXT.encode()), "--quiet"])))
    return cases


NUMERIC = ["R", "r", "d_c", "eps", "alpha", "k1", "goal_tolerance", "dt", "t_end", "max_speed"]


def field_values():
    cases = []
    for field in NUMERIC:
        for label, value in (("a string", "x"), ("an array", [1]), ("an object", {}), ("-1", -1)):
            cases.append(Case("field values", "%s = %s" % (field, label),
                              lambda c, f=field, v=value: expect_bad_input(c, ["run", base(c, **{f: v}), "--out", "o"],
                                                                           "base.json", f)))
        # null counts as absent: the default (docs/scenario-format.md)
        cases.append(Case("field values", "%s = null (its default)" % field,
                          lambda c, f=field: expect_run(c, ["run", base(c, **{f: None}), "--quiet"])))
    for field, value in (("R", 0), ("dt", 0), ("eps", 0), ("k1", 0), ("alpha", 1), ("alpha", 0), ("dimension", 4),
                         ("dimension", 2.5), ("seed", 1.5), ("controller", "nope"), ("unknown_field", 1),
                         ("agents", []), ("agents", [{"start": [0, 0]}]), ("agents", [{"start": [0, 0], "goal": [0, 0, 0]}]),
                         ("agents", [{"start": [100, 0], "goal": [0, 0]}]),
                         ("agents", [{"start": [0, 0], "goal": [1, 1]}, {"start": [0.5, 0], "goal": [-1, 1]}]),
                         ("integrator", "rk4"), ("certified", "yes"), ("fence", 3), ("events", [{"t": -1, "remove": 0}]),
                         ("events", [{"t": 1, "remove": 9}]), ("obstacles", [{"circle": {"center": [0, 0], "radius": 0}}]),
                         ("workspace", {"box": {"min": [1, 1], "max": [0, 0]}}), ("options", {"kappa": -1})):
        cases.append(Case("field values", "%s = %s" % (field, json.dumps(value)[:40]),
                          lambda c, f=field, v=value: expect_bad_input(c, ["run", base(c, **{f: v}), "--out", "o"],
                                                                       "base.json", f)))
    return cases


def settings():
    table = [("kk1=20", ["--set", "did you mean the scenario field \"k1\""]), ("agents.0.start=[1,2]", ["--set", "cannot address its elements"]),
             ("k1", ["--set", "expected KEY=VALUE"]), ("", ["--set", "expected KEY=VALUE"]), ("=5", ["--set", "expected KEY=VALUE"]),
             ("k1=1e999", ["--set", "k1"]), ("k1=nan", ["--set", "k1"]), ("k1=-3", ["--set", "k1"]),
             ("R.x=1", ["--set", "R.x"]), ("max_neighbors=2.5", ["--set", "max_neighbors"]),
             ("dt=0", ["--set", "dt"]), ("dimension=3", ["base.json", "agents[0].start", "expected 3 numbers"]), ("controller=nope", ["--set: controller", "unknown controller"]),
             ("generator.count=8", ["--set: generator", "either agents or generator"]), ("name=\udcff", ["--set", "UTF-8"]), ("options=5", ["--set", "options"]),
             ("alpha=true", ["--set", "alpha"]), ("t_end=[1]", ["--set", "t_end"]), ("neighbor_velocity=sideways", ["--set"]),
             ("eps=1e-320", ["--set", "eps"])]
    cases = []
    for setting, needles in table:
        def run(c, setting=setting, needles=needles):
            expect_bad_input(c, ["run", base(c), "--set", os.fsencode(setting), "--out", "o"], *needles)
        cases.append(Case("--set settings", repr(setting), run))
    return cases


def command_line():
    table = [(["--threads", "-1"], ["--threads"]), (["--threads", "1025"], ["--threads"]),
             (["--threads", "100000000"], ["--threads"]), (["--threads", "abc"], ["--threads"]),
             (["--dt", "-1"], ["--dt"]), (["--dt", "0"], ["--dt"]), (["--dt", "nan"], ["--dt"]),
             (["--t-end", "-1"], ["--t-end"]), (["--record-every", "-1"], ["--record-every"]),
             (["--format", "xyz"], ["--format"]), (["--controller", "lbff"], ["lbff"]),
             (["--max-memory", "1k"], ["--max-memory", "must be at least"]), (["--foo"], ["--foo"]), (["--seed", "x"], ["--seed"])]
    cases = []
    for extra, needles in table:
        cases.append(Case("command-line values", " ".join(extra),
                          lambda c, extra=extra, needles=needles: expect_bad_input(c, ["run", base(c), "--out", "o"] + extra,
                                                                                   *needles)))
    cases.append(Case("command-line values", "--out ''", lambda c: expect_bad_input(c, ["run", base(c), "--out", ""], "--out")))
    cases.append(Case("command-line values", "no scenario", lambda c: expect_bad_input(c, ["run"], "SCENARIO")))
    cases.append(Case("command-line values", "a misspelt built-in",
                      lambda c: expect_bad_input(c, ["run", "circl-8", "--out", "o"], "did you mean")))
    cases.append(Case("command-line values", "an unknown command", lambda c: expect_bad_input(c, ["rnu"], "rnu", "did you mean \"run\"")))
    return cases


def resources(limits):
    cases = [
        Case("resource limits", "fence count 1e8",
             lambda c: expect_bad_input(c, ["run", base(c, fence={"count": 100000000}), "--out", "o"], "fence")),
        Case("resource limits", "fence count 1e15",
             lambda c: expect_bad_input(c, ["run", base(c, fence={"count": 1e15}), "--out", "o"], "fence")),
        Case("resource limits", "automatic fence of R = 1e300",
             lambda c: expect_bad_input(c, ["run", base(c, R=1e300), "--out", "o"], "R")),
        Case("resource limits", "a generator of 1e9 agents",
             lambda c: expect_bad_input(c, ["run", c.write("g.json", json.dumps(
                 {"name": "g", "R": 1e6, "fence": False, "generator": {"type": "random", "count": 1000000000}})),
                 "--out", "o"], "generator.count")),
        Case("resource limits", "/dev/zero as a scenario", lambda c: expect_bad_input(c, ["run", "/dev/zero", "--out", "o"], "/dev/zero")),
        Case("resource limits", "a 2 GiB sparse file",
             lambda c: (os.truncate(c.path(c.write("big.json", "")), 2 << 30),
                        expect_bad_input(c, ["run", "big.json", "--out", "o"], "big.json"))),
        Case("resource limits", "--max-memory 64M for 2e5 agents",
             lambda c: expect_bad_input(c, ["run", c.write("g.json", json.dumps(
                 {"name": "g", "R": 3000, "fence": False, "generator": {"type": "random", "count": 200000}})),
                 "--max-memory", "64M", "--out", "o"], "memory")),
        Case("resource limits", "--threads 1024", lambda c: expect_run(c, ["run", base(c), "--threads", "1024", "--quiet"])),
    ]
    if limits:
        def ulimit(c):
            rc, out, err = c.ftnav(["run", c.write("g.json", json.dumps(
                {"name": "g", "R": 3000, "fence": False, "t_end": 0.02, "generator": {"type": "random", "count": 200000}})),
                "--out", "o", "--quiet", "--record-every", "0"], shell_prefix="ulimit -v 175000;")
            if rc not in (1, 2):
                fail("exit %d under ulimit -v 175000 (expected 1 or 2): %r" % (rc, err[:300]))
            one_line(err)
            if c.temporaries():
                fail("temporary files left: %s" % c.temporaries())
        cases.append(Case("resource limits", "2e5 agents under ulimit -v 175000", ulimit))
    return cases


def numeric_extremes(big=True):
    cases = []
    for setting in ("k1=1e200", "k1=1e300", "eps=1e-300", "alpha=1e-9", "alpha=0.999999", "goal_tolerance=1e-300",
                    "max_speed=1e-300", "max_speed=1e300", "d_c=1.98000000001", "r=1e-9"):
        cases.append(Case("numeric extremes", setting,
                          lambda c, s=setting: expect_run(c, ["run", base(c), "--set", s])))
    cases.append(Case("numeric extremes", "dt = 1e-9, 10 steps",
                      lambda c: expect_run(c, ["run", base(c), "--dt", "1e-9", "--t-end", "1e-8"])))
    # R = 1e6 m brings the automatic fence: 1.6e6 static agents, a 222 MB scenario.json. That
    # takes 14 s in Release and more than 60 s under ASan (CI, stop 19), hence its own timeout;
    # under the sanitizers (big=False) it made the sweep the last test to end (211 s), and the
    # fence's code runs there in Extremes.HugeWorkspaceWithItsFenceOneStep
    if big:
        cases.append(Case("numeric extremes", "R = 1e6, agents 1e5 m apart",
                          lambda c: expect_run(c, ["run", base(c, R=1e6, agents=[{"start": [-5e4, 0], "goal": [5e4, 0]},
                                                                            {"start": [5e4, 1], "goal": [-5e4, 1]}])],
                                               timeout=400)))
    for controller in ("lbf-paper", "gradient", "orca", "cbf-qp", "apf"):
        cases.append(Case("numeric extremes", "k1=1e300 with " + controller,
                          lambda c, ctl=controller: expect_run(c, ["run", base(c), "--controller", ctl, "--set", "k1=1e300"] +
                                                                  (["--set", "max_speed=5"] if ctl == "orca" else []))))
    return cases


def files():
    def under_regular_file(c):
        c.write("f", "x")
        rc, out, err = c.ftnav(["run", base(c), "--out", "f/o"])
        if rc != 1:
            fail("exit %d, expected 1" % rc)
        one_line(err)

    def on_device(c):
        rc, out, err = c.ftnav(["run", base(c), "--out", "/dev/full/o"])
        if rc != 1:
            fail("exit %d, expected 1" % rc)
        one_line(err)

    def stdout_full(c):
        with open("/dev/full", "w") as full:
            p = subprocess.run([c.exe, "scenarios"], cwd=c.work, stdout=full, stderr=subprocess.PIPE, timeout=30)
        if p.returncode != 1:
            fail("exit %d writing to /dev/full, expected 1" % p.returncode)

    def directory(c):
        os.mkdir(c.path("d.json"))
        rc, out, err = c.ftnav(["run", "d.json", "--out", "o"])
        if rc != 1:
            fail("exit %d for a directory, expected 1" % rc)
        one_line(err)

    return [
        Case("files and directories", "a directory as the scenario", directory),
        Case("files and directories", "/dev/null as the scenario", lambda c: expect_bad_input(c, ["run", "/dev/null", "--out", "o"], "/dev/null")),
        Case("files and directories", "a missing file", lambda c: expect_bad_input(c, ["run", "nope.json", "--out", "o"], "nope.json")),
        Case("files and directories", "--out under a regular file", under_regular_file),
        Case("files and directories", "--out on a device", on_device),
        Case("files and directories", "stdout on a full device", stdout_full),
        Case("files and directories", "verify of a missing directory", lambda c: expect_bad_input(c, ["verify", "nothing"], "nothing")),
        Case("files and directories", "verify of a file", lambda c: expect_bad_input(c, ["verify", base(c)], "base.json")),
    ]


def two_writers(rounds=3):
    def run(c):
        path = base(c, t_end=3)
        procs = [subprocess.Popen([c.exe, "run", path, "--out", "o", "--quiet", "--set", "k1=%d" % k],
                                  cwd=c.work, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE) for k in (10, 20)]
        results = [(p.wait(timeout=120), p.stderr.read().decode()) for p in procs]
        if not any(rc == 0 for rc, _ in results):
            fail("neither run finished: %r" % results)
        for rc, err in results:
            if rc == 1 and "in use by another run" not in err:
                fail("exit 1 without naming the lock: %r" % err)
            if rc not in (0, 1):
                fail("exit %d: %r" % (rc, err))
        vrc, vout, verr = c.ftnav(["verify", "o"])
        if vrc != 0:
            fail("verify exit %d on the directory two runs wrote: %r" % (vrc, (verr or vout)[-300:]))
    return [Case("two writers, one --out", "round %d" % k, run) for k in range(rounds)]


def signals():
    cases = []
    for sig, code in ((signal.SIGINT, 130), (signal.SIGTERM, 143)):
        for delay in (0.0, 0.005, 0.05, 0.3):
            def run(c, sig=sig, code=code, delay=delay):
                p = subprocess.Popen([c.exe, "run", base(c, t_end=30), "--out", "o", "--quiet"], cwd=c.work,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
                time.sleep(delay)
                p.send_signal(sig)
                rc = p.wait(timeout=120)
                err = p.stderr.read().decode()
                if c.temporaries():
                    fail("temporary files left: %s" % c.temporaries())
                if rc == 0:
                    return
                if rc == -sig and not os.path.exists(c.path("o")):
                    return  # delivered before main could install a handler: nothing was written
                if rc != code:
                    fail("exit %d after %s, expected %d: %r" % (rc, sig.name, code, err[:300]))
                if os.path.exists(c.path("o", "summary.json")):
                    if not summary_of(c).get("interrupted"):
                        fail("summary.json without interrupted: true")
                    vrc, vout, verr = c.ftnav(["verify", "o"])
                    if vrc not in (0, 3):
                        fail("verify exit %d on an interrupted run: %r" % (vrc, verr[:300]))
                elif os.path.exists(c.path("o", "run.json")):
                    fail("run.json without summary.json")
            cases.append(Case("signals during a run", "%s after %g s" % (sig.name, delay), run))
    return cases


def seal(c, run_dir):
    """Writes run.json again for the files as they are (the tampering is then verify's to find)."""
    with open(os.path.join(run_dir, "run.json")) as f:
        manifest = json.load(f)
    for name in manifest["files"]:
        data = open(os.path.join(run_dir, name), "rb").read()
        manifest["files"][name] = {"size": len(data), "sha256": hashlib.sha256(data).hexdigest()}
    with open(os.path.join(run_dir, "run.json"), "w") as f:
        json.dump(manifest, f, indent=2)


def tampered():
    def edit(transform, sealed=True, codes=(3,), controller="lbf", **scenario):
        def run(c):
            rc, out, err = c.ftnav(["run", base(c, **scenario), "--out", "o", "--quiet", "--controller", controller])
            if rc != 0:
                fail("the run to tamper with failed: %r" % err)
            p = c.path("o", "trajectory.csv")
            lines = open(p).read().splitlines(keepends=True)
            open(p, "w").write("".join(transform(lines)))
            if sealed:
                seal(c, c.path("o"))
            vrc, vout, verr = c.ftnav(["verify", "o"])
            if vrc not in codes:
                fail("verify exit %d, expected %s: %r" % (vrc, codes, (verr or vout)[-300:]))
        return run

    n = len(BASE["agents"])

    def frame(k):
        return slice(1 + k * n, 1 + (k + 1) * n)

    def drop_frame(lines):
        return lines[:1 + 5 * n] + lines[1 + 6 * n:]

    def duplicate_frame(lines):
        return lines[:1 + 6 * n] + lines[frame(5)] + lines[1 + 6 * n:]

    def swap_frames(lines):
        return lines[:1 + 5 * n] + lines[frame(6)] + lines[frame(5)] + lines[1 + 7 * n:]

    def cell(value, column=2, row=1 + 5 * n):
        def t(lines):
            cells = lines[row].rstrip("\n").split(",")
            cells[column] = value
            lines[row] = ",".join(cells) + "\n"
            return lines
        return t

    def collide(lines):  # agent 1 onto agent 0 in frame 10
        a, b = lines[1 + 10 * n].split(","), lines[2 + 10 * n].split(",")
        b[2], b[3] = a[2], str(float(a[3]) + 0.1)
        lines[2 + 10 * n] = ",".join(b)
        return lines

    def through(lines):  # agent 1 jumps across agent 0 between frames 10 and 11
        a0, a1 = lines[1 + 10 * n].split(","), lines[1 + 11 * n].split(",")
        b0, b1 = lines[2 + 10 * n].split(","), lines[2 + 11 * n].split(",")
        b0[2], b0[3] = str(float(a0[2]) - 3), a0[3]
        b1[2], b1[3] = str(float(a1[2]) + 3), a1[3]
        lines[2 + 10 * n], lines[2 + 11 * n] = ",".join(b0), ",".join(b1)
        return lines

    cases = [
        ("a deleted frame", edit(drop_frame)), ("a duplicated frame", edit(duplicate_frame)),
        ("two frames swapped", edit(swap_frames)), ("a NaN position", edit(cell("nan"))),
        ("an empty position", edit(cell(""))), ("an inf position", edit(cell("inf"))),
        ("a NaN position, orca", edit(cell("nan"), controller="orca", max_speed=5)),
        ("an empty position, apf", edit(cell(""), controller="apf")),
        ("an inf position, cbf-qp", edit(cell("inf"), controller="cbf-qp")),
        ("two agents overlapping", edit(collide)), ("a pair through each other between frames", edit(through)),
        ("a changed B", edit(cell("123", column=6))),
        ("an edit without a new manifest", edit(cell("1.5"), sealed=False, codes=(2,))),
        ("a truncated last row", edit(lambda l: l[:-1] + [l[-1][:5]], codes=(2,))),
        ("a malformed number", edit(cell("1.2.3"), codes=(2,))), ("no rows", edit(lambda l: l[:1], codes=(2,))),
    ]

    def overstated(c):
        c.ftnav(["run", base(c), "--out", "o", "--quiet"])
        s = summary_of(c)
        s["min_distance"] = s["min_distance"] + 1.0
        json.dump(s, open(c.path("o", "summary.json"), "w"))
        seal(c, c.path("o"))
        vrc, vout, verr = c.ftnav(["verify", "o"])
        if vrc != 3:
            fail("verify exit %d on a summary that overstates min_distance" % vrc)

    def no_manifest(c):
        c.ftnav(["run", base(c), "--out", "o", "--quiet"])
        os.remove(c.path("o", "run.json"))
        vrc, vout, verr = c.ftnav(["verify", "o"])
        if vrc != 2:
            fail("verify exit %d on a directory without run.json" % vrc)

    out = [Case("tampered runs", name, fn) for name, fn in cases]
    out += [Case("tampered runs", "a summary that overstates min_distance", overstated),
            Case("tampered runs", "no run.json", no_manifest)]
    return out


def determinism():
    def same(controller):
        def run(c):
            path = base(c, **({"max_speed": 5} if controller == "orca" else {}))
            digests = []
            for threads in ("1", "2"):
                rc, out, err = c.ftnav(["run", path, "--controller", controller, "--threads", threads, "--quiet", "--out", "o" + threads])
                if rc != 0:
                    fail("exit %d: %r" % (rc, err))
                digests.append([hashlib.sha256(open(c.path("o" + threads, f), "rb").read()).hexdigest() for f in DATA_FILES])
            if digests[0] != digests[1]:
                fail("data files differ between 1 and 2 threads")
        return run
    return [Case("determinism across threads", controller, same(controller))
            for controller in ("lbf", "lbf-paper", "gradient", "orca", "cbf-qp", "apf")]


def all_cases(limits):
    return (malformed_json() + field_values() + settings() + command_line() + resources(limits) + numeric_extremes(limits) +
            files() + two_writers() + signals() + tampered() + determinism())


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("exe")
    ap.add_argument("--table", action="store_true")
    ap.add_argument("--no-limits", action="store_true")
    ap.add_argument("--only", nargs="*")
    a = ap.parse_args()
    exe = os.path.abspath(a.exe)
    cases = [c for c in all_cases(not a.no_limits) if not a.only or c.cls in a.only]
    counts, failures = {}, []
    with tempfile.TemporaryDirectory(prefix="ftnav-hostile-") as root:
        for k, case in enumerate(cases):
            work = os.path.join(root, "%03d" % k)
            os.mkdir(work)
            tried, held = counts.get(case.cls, (0, 0))
            try:
                case.run(Ctx(exe, work))
                held += 1
            except AssertionError as e:
                failures.append("%s: %s: %s" % (case.cls, case.name, e))
            except subprocess.TimeoutExpired as e:
                failures.append("%s: %s: timed out (%s)" % (case.cls, case.name, e))
            counts[case.cls] = (tried + 1, held)
    if a.table:
        print("| class | tried | held |")
        print("|---|---|---|")
        for cls, (tried, held) in counts.items():
            print("| %s | %d | %d |" % (cls, tried, held))
        total = sum(t for t, _ in counts.values())
        print("| all | %d | %d |" % (total, sum(h for _, h in counts.values())))
    for f in failures:
        print("MISBEHAVED  " + f)
    print("hostile sweep: %d cases, %d misbehaved" % (len(cases), len(failures)))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
