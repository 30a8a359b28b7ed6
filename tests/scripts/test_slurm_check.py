#!/usr/bin/env python3
"""scripts/slurm-check's own logic, without Slurm: its parts on their own, and the whole check
against stand-ins for the Slurm and munge commands (first on PATH), so that each way it can end
is reached on purpose:

- --job-script is the README's job-array script with only the scene replaced; a README without
  that script is a failure (exit 1), never a skip;
- --compare-tables passes on tables that differ only in timings, and fails on a planted
  difference, a missing table, or no table at all;
- the whole check passes when the stand-in sbatch runs the array faithfully (the control), and
  fails with exit 1, not skipped, when it runs the sweep with another seed (the merged tables
  differ from compare's);
- a slurmd that cannot start or a probe job that cannot launch are skips (exit 0) that show the
  log lines saying why;
- a TERM while sbatch waits ends the check, and every daemon it started is gone afterwards.

The stand-in daemons record their pids, so that "gone" is checked for each one it started.
Needs GRANULAR_EXE (the granular executable, for the control and the planted seed)."""
import os
import pathlib
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

source = pathlib.Path(os.environ.get("GRANULAR_SOURCE",
                                     pathlib.Path(__file__).resolve().parent.parent.parent))
script = source / "scripts" / "slurm-check"
granular = os.environ.get("GRANULAR_EXE", str(source / "build" / "release" / "compare" / "granular"))
failures = []


def check(condition, what, output=""):
    if not condition:
        failures.append(f"{what}\n{output}")


def run(*args, env=None, timeout=240):  # the check's own limit is 180 s
    r = subprocess.run([str(script), *args], capture_output=True, text=True, env=env,
                       timeout=timeout)
    return r.returncode, r.stdout, r.stderr


# --- --job-script -------------------------------------------------------------------------------
code, out, err = run("--job-script")
readme = (source / "README.md").read_text()
block = readme.split("Slurm job array")[1].split("```sh\n")[1].split("```")[0]
check(code == 0, f"--job-script on the README: exit {code}", err)
expected = block.replace("granular sweep fig-density ", "granular sweep quick ", 1)
# The check's own --set options (whichever they are) come right after the scene.
got = re.sub(r"granular sweep quick( --set \S+)+ ", "granular sweep quick ", out, count=1)
check(got != out, "--job-script does not pass the check's --set options to the sweep", out)
check(got == expected, "--job-script is not the README's block with only its scene replaced",
      f"expected:\n{expected}\ngot:\n{out}")
check("$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" in out, "--job-script lost the shard", out)

with tempfile.TemporaryDirectory() as tmp:
    bare = pathlib.Path(tmp) / "README.md"
    bare.write_text(readme.replace("Slurm job array", "A job array"))
    code, out, err = run("--job-script", str(bare))
    check(code == 1 and "skipped" not in out + err and "failed" in err,
          f"--job-script on a README without the script: exit {code}, expected 1 (failed)", out + err)
    bad = pathlib.Path(tmp) / "README2.md"
    bad.write_text(readme.replace("--jobs 2 --out runs/fig-density", "--jobs 2 --out /tmp/x"))
    code, out, err = run("--job-script", str(bad))
    check(code == 1 and "/tmp/x" in err,
          f"--job-script on a script writing outside its directory: exit {code}, expected 1", err)

# --- --compare-tables ---------------------------------------------------------------------------
comparison = ("# units: e [1], nu [1], a2_md [1], a2_md_se [1], md_seconds [s]\n"
              "e,nu,a2_md,a2_md_se,md_seconds\n"
              "0.3,0.0429,0.06116394493019252,0.010155403196886206,{s}\n")
sonine = "method,e,nu,a2\nmd,0.3,0.0429,0.06116394493019252\n"
with tempfile.TemporaryDirectory() as tmp:
    a, b = pathlib.Path(tmp) / "a", pathlib.Path(tmp) / "b"
    for d, s in ((a, "3.01"), (b, "0.82")):
        (d / "points").mkdir(parents=True)
        (d / "comparison.csv").write_text(comparison.format(s=s))
        (d / "sonine.csv").write_text(sonine)
        (d / "run.json").write_text('{"seconds": %s}' % s)
    (a / "points" / "only_here.json").write_text("{}")  # below the top level: not a table
    code, out, _ = run("--compare-tables", str(a), str(b))
    check(code == 0, f"--compare-tables on tables differing in seconds only: exit {code}", out)

    (b / "comparison.csv").write_text(comparison.format(s="0.82").replace("0.06116394493019252",
                                                                          "0.06116394493019253"))
    code, out, _ = run("--compare-tables", str(a), str(b))
    check(code == 1 and "comparison.csv" in out,
          f"--compare-tables on a planted difference: exit {code}, expected 1 naming the file", out)

    (b / "comparison.csv").write_text(comparison.format(s="0.82"))
    (b / "sonine.csv").unlink()
    code, out, _ = run("--compare-tables", str(a), str(b))
    check(code == 1 and "sonine.csv" in out,
          f"--compare-tables with a missing table: exit {code}, expected 1 naming it", out)

    for d in (a, b):
        for f in d.glob("*.csv"):
            f.unlink()
    code, out, _ = run("--compare-tables", str(a), str(b))
    check(code == 1, f"--compare-tables on directories without tables: exit {code}, expected 1", out)

code, _, err = run("--compare-tables", "/nonexistent-a", "/nonexistent-b")
check(code == 2, f"--compare-tables on a missing directory: exit {code}, expected 2", err)
code, _, err = run(str(source / "no-such-granular"))
check(code == 2 and "no-such-granular" in err,
      f"a GRANULAR that does not exist: exit {code}, expected 2 naming it", err)

# --- the whole check, against stand-ins ---------------------------------------------------------
DAEMON = ("#!" + sys.executable + "\n"
          "import os, sys, time\n"
          'open(os.path.join(os.environ["FAKE_DIR"], "pids"), "a").write(f"{os.getpid()}\\n")\n')
FAKES = {
    # The packages count as installed, so that nothing is installed by this test.
    "dpkg-query": 'echo "install ok installed"\n',
    "mungekey": 'for a; do case $a in --keyfile=*) : >"${a#--keyfile=}" ;; esac; done\n',
    "munge": "echo credential\n",
    "unmunge": "cat >/dev/null; echo 'STATUS: Success (0)'\n",
    # The daemons are Python scripts run by their own name (so that /proc's comm is the daemon's
    # name, as the outer part checks before it kills a pid): they record their pid and wait for
    # TERM; munged first binds its socket (the check waits for it).
    "munged": DAEMON + (
        'socket_path = next(a.split("=", 1)[1] for a in sys.argv if a.startswith("--socket="))\n'
        'open(os.path.join(os.environ["FAKE_DIR"], "socket"), "w").write(socket_path)\n'
        'import socket\n'
        's = socket.socket(socket.AF_UNIX)\n'
        's.bind(socket_path)\n'
        'time.sleep(600)\n'),
    "slurmctld": DAEMON + "time.sleep(600)\n",
    "slurmd": DAEMON + (
        'if os.environ["FAKE_MODE"] == "slurmd-fails":\n'
        '    sys.exit("slurmd: fatal: planted: this machine cannot run slurmd")\n'
        'time.sleep(600)\n'),
    "scontrol": 'echo "Slurmctld(primary) at $(hostname -s) is UP"\n',
    "sinfo": ('case "$*" in *-R*) echo "REASON USER TIMESTAMP NODELIST" ;; '
              '*) [ "$FAKE_MODE" = slurmd-fails ] && echo unknown || echo idle ;; esac\n'),
    "squeue": ":\n",
    "scancel": ":\n",
    # sbatch --wait: the probe (--wrap) and the array, each task in turn as Slurm would set it.
    "sbatch": r'''array= output= wrap= job=
while [ $# -gt 0 ]; do
  case $1 in
    --array=*) array=${1#--array=} ;;
    --output=*) output=${1#--output=} ;;
    --wrap) shift; wrap=$1 ;;
    --wait|--quiet) ;;
    *) job=$1 ;;
  esac
  shift
done
if [ -n "$wrap" ]; then
  if [ "$FAKE_MODE" = probe-fails ]; then
    echo "sbatch: error: Batch job submission failed: planted: no node can launch it" >&2
    exit 1
  fi
  sh -c "$wrap" >"$output"
  exit
fi
if [ "$FAKE_MODE" = hang ]; then
  echo $$ >"$FAKE_DIR/sbatch-waiting"
  exec sleep 600
fi
# planted: the sweep runs with another seed, so its tables cannot be compare's.
[ "$FAKE_MODE" = planted ] && sed -i 's/granular sweep \([^ ]*\)/granular sweep \1 --set scene.seed=2002/' "$job"
first=${array%-*} last=${array#*-} rc=0
for i in $(seq "$first" "$last"); do
  SLURM_ARRAY_TASK_ID=$i SLURM_ARRAY_TASK_COUNT=$((last - first + 1)) sh "$job" \
    >"$(echo "$output" | sed "s/%a/$i/")" 2>&1 || rc=1
done
exit $rc
''',
}


def fake_env(tmp, mode):
    bin_dir = tmp / "bin"
    bin_dir.mkdir(exist_ok=True)
    for name, body in FAKES.items():
        p = bin_dir / name
        p.write_text(body if body.startswith("#!") else "#!/bin/sh\n" + body)
        p.chmod(0o755)
    env = dict(os.environ, PATH=f"{bin_dir}:{os.environ['PATH']}", FAKE_DIR=str(tmp),
               FAKE_MODE=mode)
    env.pop("CI", None)
    (tmp / "pids").write_text("")
    return env


def alive(pid):
    try:
        state = pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state != "Z"


def daemons_gone(tmp, what):
    pids = [int(p) for p in (tmp / "pids").read_text().split()]
    check(len(pids) >= 2, f"{what}: the stand-in daemons did not start ({pids})")
    # A daemon sent KILL by the check is gone only once the kernel has ended it: wait for that
    # state (bounded), rather than look once at a process that may still be dying.
    deadline = time.monotonic() + 20
    left = [p for p in pids if alive(p)]
    while left and time.monotonic() < deadline:
        time.sleep(0.05)
        left = [p for p in pids if alive(p)]
    check(not left, f"{what}: daemons left running: {left}")
    for p in left:
        os.kill(p, signal.SIGKILL)


have_granular = os.access(granular, os.X_OK)
for mode in ("control", "planted", "slurmd-fails", "probe-fails"):
    if mode in ("control", "planted") and not have_granular:
        failures.append(f"{mode}: no granular executable at {granular} (set GRANULAR_EXE)")
        continue
    tmp = pathlib.Path(tempfile.mkdtemp())
    try:
        env = fake_env(tmp, mode)
        code, out, err = run(granular, env=env)
        text = out + err
        if mode == "control":
            check(code == 0 and "passed" in out and "skipped" not in text,
                  f"control (faithful sbatch): exit {code}, expected 0 and passed", text)
        elif mode == "planted":
            check(code == 1 and "failed: the merged tables" in err and "comparison.csv" in text
                  and "skipped" not in text,
                  f"planted difference: exit {code}, expected 1 naming comparison.csv", text)
        elif mode == "slurmd-fails":
            check(code == 0 and "skipped: node" in out and "planted: this machine cannot run slurmd" in out,
                  f"slurmd that cannot start: exit {code}, expected a skip with its log line", text)
        else:
            check(code == 0 and "skipped: a one-line job does not run" in out
                  and "planted: no node can launch it" in out,
                  f"probe that cannot launch: exit {code}, expected a skip with sbatch's line", text)
        daemons_gone(tmp, mode)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

def children(pid):
    out = []
    for stat in pathlib.Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (FileNotFoundError, ProcessLookupError):
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


# While sbatch --wait waits (the signal is sent once the stand-in sbatch says it is waiting, so
# nothing races): a TERM to the check ends it through its trap, which stops every daemon; a KILL
# of the bounded part, whose trap then cannot run, leaves it to the outer part to kill the
# daemons (and sbatch) and remove the temporary directory.
for how in ("TERM", "KILL"):
    tmp = pathlib.Path(tempfile.mkdtemp())
    try:
        env = fake_env(tmp, "hang")
        exe = granular if have_granular else "/bin/true"
        p = subprocess.Popen([str(script), exe], env=env, stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True)
        waiting = tmp / "sbatch-waiting"
        deadline = time.monotonic() + 150
        while not waiting.exists() and p.poll() is None and time.monotonic() < deadline:
            time.sleep(0.1)
        check(waiting.exists(), f"{how}: the stand-in sbatch was never reached")
        if p.poll() is None:
            if how == "TERM":
                p.send_signal(signal.SIGTERM)
            else:
                # The outer part's one child is timeout, whose one child is the bounded part.
                (bounded,) = [c for t in children(p.pid) for c in children(t)]
                os.kill(bounded, signal.SIGKILL)
        out, _ = p.communicate(timeout=60)
        expected = 143 if how == "TERM" else 137
        check(p.returncode == expected, f"{how} while waiting: exit {p.returncode}, expected {expected}", out)
        daemons_gone(tmp, f"{how} while waiting")
        sbatch = int(waiting.read_text())
        deadline = time.monotonic() + 20  # as for the daemons: wait for a KILLed sbatch to end
        while alive(sbatch) and time.monotonic() < deadline:
            time.sleep(0.05)
        check(not alive(sbatch), f"{how} while waiting: sbatch ({sbatch}) left running", out)
        if alive(sbatch):
            os.kill(sbatch, signal.SIGKILL)
        work = pathlib.Path((tmp / "socket").read_text().strip()).parent.parent
        check(not work.exists(), f"{how} while waiting: {work} left behind", out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

if failures:
    print("\n".join(failures))
    print(f"{len(failures)} failed")
    sys.exit(1)
print("slurm-check: job script, table comparison, pass, planted difference, skips and TERM all as expected")
