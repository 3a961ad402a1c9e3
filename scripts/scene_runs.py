"""What scripts/run_quick_runs.py and scripts/time_full_runs.py share: the scene parameter files
(paramfiles/{cmz,ring,cnd}), the commands in their headers, making the ICs once per distinct
command, running gcturb on 2 ranks with its wall and CPU time, reading cpu.txt, and writing a
section of docs/scene_runs.md.
"""
import hashlib
import os
import platform
import re
import resource
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests/regression"))
sys.path.insert(0, str(ROOT))
from cases import read_parameters  # noqa: E402,F401  (re-exported for the scripts)

MPIRUN = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", "2"]
SCENES = ("cmz", "ring", "cnd")
# Other engineers benchmark on this machine: the scene runs yield to them.
NICENESS = 10


def be_nice(niceness=NICENESS):
    """Raises this process's niceness to `niceness` (children inherit it); a process already
    started under `nice -n 10` is left as it is rather than pushed to 20."""
    current = os.nice(0)
    if current < niceness:
        os.nice(niceness - current)


def is_quick(stem):
    """A quick run: name ends in _quick, or _quick_thesis (its sibling with the thesis's kick
    rule, which runs only when named)."""
    return stem.endswith("_quick") or stem.endswith("_quick_thesis")


def scene_params(quick, names=()):
    """The quick (is_quick) or the full parameter files of the three scenes, sorted; only those
    whose stem is in `names`, in that order, if any are given (to run the most wanted first
    when time is short); without names, the 16 runs of the thesis (no _thesis siblings)."""
    params = sorted((p for d in SCENES for p in (ROOT / "paramfiles" / d).glob("*.param")
                     if is_quick(p.stem) == quick and (p.stem in names if names else not p.stem.endswith("_thesis"))),
                    key=lambda p: (list(names).index(p.stem) if names else 0, p))
    missing = set(names) - {p.stem for p in params}
    if missing:
        raise SystemExit(f"no {'quick' if quick else 'full'} parameter file named {', '.join(sorted(missing))} "
                         f"in paramfiles/{{{','.join(SCENES)}}}")
    return params


def header_commands(param):
    """(setup, IC command) from the parameter file's header lines `% make SETUP=x` and
    `% build/x/gcturb-ics ...   (N particles)`."""
    text = param.read_text()
    setup = re.search(r"^% make SETUP=(\S+)", text, re.M).group(1)
    ics = re.search(r"^% (build/\S+/gcturb-ics .*?)(?:\s{3}\(|$)", text, re.M).group(1).strip()
    return setup, ics


def make_ics(ics_cmd, ic_name, work):
    """Runs the header's IC command once (later calls with the same command reuse the file) in
    its own directory work/ics/<hash of the command>: two commands that differ only in the
    build (e.g. ring and ring_nosg) write the same file name. Returns (path, seconds taken,
    0 if reused)."""
    where = Path(work) / "ics" / hashlib.sha1(ics_cmd.encode()).hexdigest()[:10]
    path = where / ic_name
    if path.exists():
        return path, 0.0
    where.mkdir(parents=True, exist_ok=True)
    argv = shlex.split(ics_cmd)
    argv[0] = str(ROOT / argv[0])
    t0 = time.time()
    proc = subprocess.run(argv, cwd=where, capture_output=True, text=True)
    if proc.returncode != 0 or not path.exists():
        raise RuntimeError(f"IC command failed ({proc.returncode}): {ics_cmd}\n{proc.stderr.strip()[-500:]}")
    return path, time.time() - t0


def run_gcturb(exe, param, cwd, timeout=None):
    """Runs `mpirun -np 2 exe param` in cwd, one thread per rank (2 ranks fill the 2 cores).
    Returns (CompletedProcess or None on timeout, wall s, CPU s of all ranks, 1-min load at start)."""
    load = os.getloadavg()[0]
    cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.time()
    # its own process group, so that a run that times out is stopped with all its ranks
    with subprocess.Popen(MPIRUN + [str(exe), str(param)], cwd=cwd, stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True, start_new_session=True,
                          env=dict(os.environ, OMP_NUM_THREADS="1")) as popen:
        try:
            stdout, stderr = popen.communicate(timeout=timeout)
            proc = subprocess.CompletedProcess(popen.args, popen.returncode, stdout, stderr)
        except subprocess.TimeoutExpired:
            os.killpg(popen.pid, signal.SIGTERM)
            popen.communicate()
            proc = None
    wall = time.time() - t0
    cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = cpu1.ru_utime + cpu1.ru_stime - cpu0.ru_utime - cpu0.ru_stime
    return proc, wall, cpu, load


def cpu_totals(path):
    """Step number -> cumulative wall seconds, from cpu.txt."""
    totals, step = {}, None
    for line in Path(path).read_text().splitlines():
        m = re.match(r"Step (\d+),", line)
        if m:
            step = int(m.group(1))
        elif step is not None and line.strip():
            totals[step] = float(line.split()[0])
            step = None
    return totals


def machine():
    """Commit, host and CPU, for the header of a table of timings."""
    commit = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=ROOT, capture_output=True,
                            text=True).stdout.strip()
    # the tables and pictures the scripts write themselves do not make the code dirty
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", ".",
                            ":!docs/scene_runs.md", ":!docs/figures"], cwd=ROOT,
                           capture_output=True, text=True).stdout.strip()
    cpu = platform.processor()
    try:
        cpu = next(line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return (f"commit {commit}{' (with uncommitted changes)' if dirty else ''}, host {platform.node()}, "
            f"{os.cpu_count()} cores ({cpu}), {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")


def write_section(markdown, title, body):
    """Replaces (or appends) the section `## title` of the markdown file with body, leaving
    the other sections as they are."""
    markdown = Path(markdown)
    text = markdown.read_text() if markdown.exists() else "# Scene runs\n"
    section = f"## {title}\n\n{body.rstrip()}\n"
    pattern = re.compile(rf"^## {re.escape(title)}\n.*?(?=^## |\Z)", re.M | re.S)
    if pattern.search(text):
        text = pattern.sub(lambda _: section + "\n", text).rstrip() + "\n"
    else:
        text = text.rstrip() + "\n\n" + section
    markdown.parent.mkdir(parents=True, exist_ok=True)
    markdown.write_text(text)


def existing_rows(markdown, title):
    """Run name -> table row of the section's table, to keep the rows of runs not re-run."""
    if not Path(markdown).exists():
        return {}
    text = Path(markdown).read_text()
    start = text.find(f"## {title}\n")
    if start < 0:
        return {}
    end = text.find("\n## ", start + 1)
    rows = {}
    for line in text[start:end if end > 0 else len(text)].splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if line.startswith("| ") and cells[0] not in ("run", "") and not cells[0].startswith("---"):
            rows[cells[0]] = line
    return rows
