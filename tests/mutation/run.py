#!/usr/bin/env python3
"""The mutation harness: plants each one-line physics bug of mutations.py in a scratch copy of
the repository, builds the setups it touches, runs the tests that should catch it, and reports
which did. A mutation that no test catches is a hole in the suite: the harness then exits 1.

    /usr/bin/python3 tests/mutation/run.py                    # every mutation (what `make mutate` runs)
    /usr/bin/python3 tests/mutation/run.py coriolis-sign b22-sign
    /usr/bin/python3 tests/mutation/run.py --list
    /usr/bin/python3 tests/mutation/run.py --report docs/mutation_report.md

It is too slow for every CI run (a build and a few program-level runs per mutation, about an
hour on 2 cores): run it before a release and whenever a physics file changes. Before the
mutations it runs every named test on the unmutated copy (the baseline): a test that already
fails there would "catch" anything, so the harness stops.

The scratch copy holds the tracked and untracked (not ignored) files of this work tree, so
uncommitted changes are tested too; the report names the commit and says when the tree was
dirty. Builds use ccache when it is installed (only the mutated file's objects recompile).
"""
import argparse
import datetime
import os
import shutil
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(Path(__file__).resolve().parent))
from mutations import MUTATIONS  # noqa: E402

MPIRUN = ["mpirun", "--allow-run-as-root", "--oversubscribe"]
PYTHON = "/usr/bin/python3" if Path("/usr/bin/python3").exists() else sys.executable


def check_mutation(m, root=ROOT):
    """The reasons a mutation cannot be planted as written (an empty list when it can)."""
    problems = []
    path = root / m["file"]
    if not path.exists():
        return [f"{m['id']}: {m['file']} does not exist"]
    count = path.read_text().count(m["find"])
    if count != 1:
        problems.append(f"{m['id']}: the text to replace occurs {count} times in {m['file']} (must be once)")
    if m["find"] == m["replace"]:
        problems.append(f"{m['id']}: the replacement is the same text")
    if not m.get("tests"):
        problems.append(f"{m['id']}: names no test")
    return problems


def copy_tree(dest):
    """The work tree's tracked and untracked, not ignored, files (no build/) into dest."""
    names = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=ROOT,
                           check=True, capture_output=True).stdout.decode().split("\0")
    for name in filter(None, names):
        src = ROOT / name
        if src.is_file():
            target = dest / name
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, target)


def build(tree, setups, log):
    env = dict(os.environ)
    cxx = ["CXX=ccache mpicxx"] if shutil.which("ccache") else []
    if cxx:
        env.setdefault("CCACHE_BASEDIR", str(tree.parent))
        env.setdefault("CCACHE_NOHASHDIR", "1")
    jobs = str(os.cpu_count() or 2)
    for setup in setups:
        targets = ["all", "unit-tests"] if setup == "generic" else ["all"]
        proc = subprocess.run(["make", "--no-print-directory", f"-j{jobs}", f"SETUP={setup}", *targets, *cxx],
                              cwd=tree, env=env, capture_output=True, text=True)
        log.write(proc.stdout + proc.stderr)
        if proc.returncode != 0:
            return f"make SETUP={setup} failed:\n{proc.stderr[-2000:]}"
    return None


def run_unit_test(tree, test, log, timeout):
    """True when unit:binary[:filter][@ranks] passes."""
    spec, _, ranks = test[5:].partition("@")
    binary, _, pattern = spec.partition(":")
    cmd = [str(tree / "build/generic/tests" / binary)]
    if pattern:
        cmd.append(f"--gtest_filter={pattern}")
    if ranks and int(ranks) > 1:
        cmd = MPIRUN + ["-np", ranks] + cmd
    try:
        proc = subprocess.run(cmd, cwd=tree, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        log.write(f"$ {' '.join(cmd)}\n(timed out after {timeout} s)\n")
        return False
    log.write(f"$ {' '.join(cmd)}\n{proc.stdout[-6000:]}{proc.stderr[-3000:]}\n")
    return proc.returncode == 0


def run_pytest(tree, nodes, log, timeout):
    """{node: passed} for pytest node ids, run in one pytest process (so that the tests share
    their fixtures' runs); a node id without parameters stands for all its parameter sets."""
    report = tree.parent / "junit.xml"
    report.unlink(missing_ok=True)
    cmd = [PYTHON, "-m", "pytest", "-q", "-p", "no:cacheprovider", f"--junitxml={report}", *nodes]
    env = dict(os.environ, GCTURB_BUILD_ROOT=str(tree / "build"), PYTHONDONTWRITEBYTECODE="1")
    try:
        proc = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True, timeout=timeout)
        log.write(f"$ {' '.join(cmd)}\n{proc.stdout[-8000:]}{proc.stderr[-3000:]}\n")
    except subprocess.TimeoutExpired:
        log.write(f"$ {' '.join(cmd)}\n(timed out after {timeout} s)\n")
        return {n: False for n in nodes}
    failed, ran = set(), set()
    if report.exists():
        for case in ET.parse(report).getroot().iter("testcase"):
            path = case.get("classname", "").replace(".", "/") + ".py"
            name = f"{path}::{case.get('name')}"
            ran.add(name)
            if case.find("failure") is not None or case.find("error") is not None:
                failed.add(name)
    result = {}
    for n in nodes:
        mine = [r for r in ran if r == n or r.startswith(n + "[")]
        # A node that did not run at all (a collection error) counts as failing.
        result[n] = bool(mine) and not any(r in failed for r in mine)
    return result


def run_tests(tree, tests, log, timeout):
    """{test: passed} for pytest node ids and unit:... tests."""
    result = run_pytest(tree, [t for t in tests if not t.startswith("unit:")], log, timeout) \
        if any(not t.startswith("unit:") for t in tests) else {}
    for t in tests:
        if t.startswith("unit:"):
            result[t] = run_unit_test(tree, t, log, timeout)
    return result


def source_state():
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                            text=True).stdout.strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                           capture_output=True, text=True).stdout.strip()
    return commit + (" with uncommitted changes" if dirty else "")


def write_report(path, results, state, seconds):
    lines = ["# Mutation report", "",
             f"Made by `tests/mutation/run.py` on {datetime.date.today().isoformat()} from {state}, "
             f"in {seconds / 60:.0f} min. Each row is one bug planted in a scratch copy of the repository "
             "(tests/mutation/mutations.py says what and why), the setups it touches rebuilt, and the "
             "tests it names run; a test that fails has caught the bug. Every named test passed on the "
             "unmutated copy first.", "",
             "| mutation | file | what it breaks | caught by | not caught by |", "| --- | --- | --- | --- | --- |"]
    for m, caught, missed, error in results:
        got = error or (", ".join(f"`{t}`" for t in caught) if caught else "**NOTHING**")
        lines.append(f"| {m['id']} | `{m['file']}` | {m['why']} | {got} | {', '.join(f'`{t}`' for t in missed)} |")
    holes = [m["id"] for m, caught, _, _ in results if not caught]  # a mutation that does not build is a hole too
    lines += ["", f"{len(results) - len(holes)} of {len(results)} mutations caught."
              + (f" Not caught: {', '.join(holes)}." if holes else ""), ""]
    Path(path).write_text("\n".join(lines))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("ids", nargs="*", help="mutations to run (default: all)")
    ap.add_argument("--list", action="store_true", help="list the mutations and exit")
    ap.add_argument("--report", help="write the markdown report here (e.g. docs/mutation_report.md)")
    ap.add_argument("--keep", action="store_true", help="keep the scratch copy and its logs")
    ap.add_argument("--no-baseline", action="store_true", help="skip the run on the unmutated copy")
    ap.add_argument("--timeout", type=int, default=900, help="seconds one test may take")
    ap.add_argument("--required", action="store_true",
                    help="only the mutations marked required (the bugs the suite was first shown to miss)")
    args = ap.parse_args()

    by_id = {m["id"]: m for m in MUTATIONS}
    if args.list:
        for m in MUTATIONS:
            print(f"{m['id']:28s} {m['file']:40s} {m['why']}")
        return 0
    unknown = [i for i in args.ids if i not in by_id]
    if unknown:
        print(f"run.py: no mutation named {', '.join(unknown)} (see --list)", file=sys.stderr)
        return 2
    chosen = [by_id[i] for i in args.ids] if args.ids else MUTATIONS
    if args.required:
        chosen = [m for m in chosen if m.get("required")]
    problems = [p for m in chosen for p in check_mutation(m)]
    if problems:
        print("\n".join(problems), file=sys.stderr)
        return 2

    start = time.time()
    state = source_state()
    scratch = Path(tempfile.mkdtemp(prefix="gcturb-mutate-"))
    tree = scratch / "gcturb"
    log_path = scratch / "mutate.log"
    print(f"scratch copy: {tree}; log: {log_path}", flush=True)
    copy_tree(tree)
    setups = sorted({s for m in chosen for s in m["setups"]} | {"generic"})
    tests = list(dict.fromkeys(t for m in chosen for t in m["tests"]))
    results = []
    with open(log_path, "w") as log:
        error = build(tree, setups, log)
        if error:
            print(error, file=sys.stderr)
            return 1
        if not args.no_baseline:
            baseline = run_tests(tree, tests, log, args.timeout * len(tests))
            failing = [t for t in tests if not baseline[t]]
            if failing:
                print("these tests fail on the unmutated copy (fix them first):\n  " + "\n  ".join(failing),
                      file=sys.stderr)
                return 1
            print(f"baseline: {len(tests)} tests pass unmutated ({(time.time() - start) / 60:.1f} min)", flush=True)
        for m in chosen:
            t0 = time.time()
            path = tree / m["file"]
            original = path.read_text()
            path.write_text(original.replace(m["find"], m["replace"]))
            log.write(f"\n===== {m['id']}: {m['file']}\n")
            caught, missed = [], []
            error = build(tree, m["setups"] or ["generic"], log)
            if error:
                error = "does not build"
            else:
                passed = run_tests(tree, m["tests"], log, args.timeout * len(m["tests"]))
                for t in m["tests"]:
                    (missed if passed[t] else caught).append(t)
            path.write_text(original)  # a new mtime: the next build recompiles the restored file
            results.append((m, caught, missed, error))
            verdict = error or ("caught by " + ", ".join(caught) if caught else "NOT CAUGHT")
            print(f"{m['id']:28s} {verdict}  ({time.time() - t0:.0f} s)", flush=True)
        build(tree, setups, log)  # leave the scratch build unmutated (for --keep)
    seconds = time.time() - start
    if args.report:
        write_report(args.report, results, state, seconds)
        print(f"report: {args.report}")
    if not args.keep:
        shutil.rmtree(scratch, ignore_errors=True)
    holes = [m["id"] for m, caught, _, error in results if not caught]
    print(f"{len(results) - len(holes)} of {len(results)} mutations caught"
          + (f"; not caught: {', '.join(holes)}" if holes else ""))
    return 1 if holes else 0


if __name__ == "__main__":
    sys.exit(main())
