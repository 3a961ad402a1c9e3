#!/usr/bin/env python3
"""Runs every gcturb test and ends with the line `N passed, N failed`.

- Unit tests: each GoogleTest binary <build>/tests/test_X, on the rank counts listed for it
  in tests/unit/ranks.txt (1 rank when it is not listed); every test case on every rank count
  counts once. --also-unit DIR runs DIR/tests/test_X as well (make test: the x86-64-v2 build
  of the SIMD layer's plain side, `make scalar-tests`).
- Python tests (physics, files, command line): pytest over tests/, with the binaries found
  under GCTURB_BUILD_ROOT (default build/).

Usage: python3 tests/run_tests.py [--build build/generic] [--also-unit DIR] [-k PATTERN] [--no-unit]
       [--no-pytest]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MPIRUN = ["mpirun", "--allow-run-as-root", "--oversubscribe"]


def rank_counts():
    counts = {}
    path = ROOT / "tests/unit/ranks.txt"
    if path.exists():
        for line in path.read_text().splitlines():
            line = line.split("#")[0].split()
            if line:
                counts[line[0]] = [int(n) for n in line[1:]]
    return counts


def run_gtest(binary, ranks, pattern, label):
    """Returns (passed, failed, names of failures)."""
    with tempfile.TemporaryDirectory() as tmp:
        report = Path(tmp) / "report.json"
        cmd = [str(binary), f"--gtest_output=json:{report}"]
        if pattern:
            cmd.append(f"--gtest_filter=*{pattern}*")
        if ranks > 1:
            cmd = MPIRUN + ["-np", str(ranks)] + cmd
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        label = f"{label} (np {ranks})"
        if not report.exists():
            sys.stdout.write(proc.stdout[-4000:] + proc.stderr[-4000:])
            return 0, 1, [f"{label}: crashed (exit {proc.returncode})"]
        try:
            data = json.loads(report.read_text())
        except json.JSONDecodeError as e:
            sys.stdout.write(proc.stdout[-4000:] + proc.stderr[-4000:])
            return 0, 1, [f"{label}: unreadable report ({e})"]
        passed = failed = 0
        failures = []
        for suite in data.get("testsuites", []):
            for case in suite.get("testsuite", []):
                if case.get("status") != "RUN" or case.get("result") == "SKIPPED":
                    continue
                if case.get("failures"):
                    failed += 1
                    failures.append(f"{label}: {suite['name']}.{case['name']}")
                else:
                    passed += 1
        if proc.returncode != 0 and failed == 0:
            failed, failures = 1, [f"{label}: exit {proc.returncode} with no failed case"]
        if failed:
            sys.stdout.write(proc.stdout[-6000:] + proc.stderr[-3000:])
        return passed, failed, failures


def run_pytest(build_root, pattern):
    with tempfile.TemporaryDirectory() as tmp:
        report = Path(tmp) / "junit.xml"
        cmd = [sys.executable, "-m", "pytest", "-q", "-rfE", "-p", "no:cacheprovider",
               f"--junitxml={report}", "tests"]
        if pattern:
            cmd += ["-k", pattern]
        env = dict(os.environ, GCTURB_BUILD_ROOT=str(build_root), PYTHONDONTWRITEBYTECODE="1")
        proc = subprocess.run(cmd, cwd=ROOT, env=env)
        if proc.returncode == 5:  # no tests collected
            return 0, 0, []
        if not report.exists():
            return 0, 1, [f"pytest: exit {proc.returncode}, no report"]
        passed = failed = 0
        failures = []
        cases = list(ET.parse(report).getroot().iter("testcase"))
        # The slowest tests, so that the suite's time stays visible (the budget: make test well
        # under 20 minutes on 2 cores).
        slowest = sorted(cases, key=lambda c: -float(c.get("time") or 0))[:10]
        print("slowest: " + ", ".join(f"{c.get('name')} {float(c.get('time') or 0):.0f} s" for c in slowest))
        for case in cases:
            name = f"{case.get('classname')}.{case.get('name')}"
            if case.find("skipped") is not None:
                continue
            if case.find("failure") is not None or case.find("error") is not None:
                failed += 1
                failures.append(name)
            else:
                passed += 1
        if proc.returncode not in (0, 1) and failed == 0:
            failed, failures = 1, [f"pytest: exit {proc.returncode}"]
        return passed, failed, failures


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build/generic", help="build directory holding tests/ (unit tests)")
    ap.add_argument("--also-unit", action="append", default=[], metavar="DIR",
                    help="another build directory whose tests/test_* also run")
    ap.add_argument("-k", dest="pattern", default="", help="run only tests whose name contains this")
    ap.add_argument("--no-unit", action="store_true")
    ap.add_argument("--no-pytest", action="store_true")
    args = ap.parse_args()
    build = (ROOT / args.build).resolve()
    passed = failed = 0
    failures = []
    if not args.no_unit:
        counts = rank_counts()
        for d in [build] + [(ROOT / a).resolve() for a in args.also_unit]:
            binaries = sorted(p for p in (d / "tests").glob("test_*") if p.is_file() and os.access(p, os.X_OK))
            if not binaries:
                print(f"run_tests: no unit-test binaries in {d}/tests (run make unit-tests or make scalar-tests)")
                failed += 1
            for b in binaries:
                label = b.name if d == build else f"{d.name}/{b.name}"
                for n in counts.get(b.name, [1]):
                    p, f, names = run_gtest(b, n, args.pattern, label)
                    print(f"unit  {label:32s} np {n}: {p} passed, {f} failed", flush=True)
                    passed, failed, failures = passed + p, failed + f, failures + names
    if not args.no_pytest:
        p, f, names = run_pytest(build.parent, args.pattern)
        print(f"pytest: {p} passed, {f} failed", flush=True)
        passed, failed, failures = passed + p, failed + f, failures + names
    for name in failures:
        print(f"FAILED {name}")
    print(f"{passed} passed, {failed} failed")
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
