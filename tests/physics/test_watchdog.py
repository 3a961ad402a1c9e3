"""The run's watchdog through the program (docs/physics.md, "The watchdog"; the unit tests of
tests/unit/test_watchdog.cpp plant each trip, NaN included, in a particle store): a run whose
particles run away stops with exit status 1 and a message naming the particle, the dominant term,
the step and the time, and keeps the snapshots written before; a normal driven cmz run passes.

The runs: the cmz setup on the regression case's clouds (5 of 300 particles, tests/stress/run.py
makes them), 1000-yr steps.
- Speed: a gas particle at 1e5 pc with ExternalPressureDensityFloor 0, the thesis's P_ext term,
  which flings it to ~1e5 km/s in the first step (docs/physics.md, "External pressure"); the
  limit there is 10 x the escape speed, ~1e4 km/s. With the watchdog off (WatchdogSpeedFactor 0,
  WatchdogEnergyTolerance 0) the same run ends with exit 0, as every run did before.
- Energy: fixed steps of 0.1 Myr, 100 times the thesis's: the leapfrog's energy error of a step
  reaches 3.8e-3 of the energy scale at step 5. The run sets WatchdogEnergyTolerance 1e-3: the
  default, 0.2, sits above the noisiest existing test, the isothermal sphere imploding from rest
  under P_ext = 10 P (6e-2 at its step 2; docs/physics.md, "The watchdog"), so that it stops
  only what a runaway does.
- The driven cmz run: 20 steps with an injection every 2 (TurbEnergyIn 1e47 erg), 2 ranks; its
  per-step energy residual is 2e-7 of the scale (tests/regression/README.md measures the cases).

- The restart: the energy-jump run stopped at step 4 (TimeMax) and continued with start flag 1
  must stop at step 5 with the uninterrupted run's message: the restart files carry the
  watchdog's baseline (docs/formats.md, "Restart files"); continued with
  WatchdogEnergyTolerance 0 instead, it reaches TimeMax (the watchdog's keys may change on a
  restart).

Run time: about 15 s (the restart test 4 s)."""
from stress.run import CMZ_STEP, OMEGA_BAR, cmz_clouds, cmz_params
from support import run_gcturb

SETUP = "cmz"


def far_particle_run(d, **extra):
    d.mkdir(parents=True, exist_ok=True)
    cmz_clouds(d, [([1e5, 0.0, 0.0], [0.0, -OMEGA_BAR * 1e5, 0.0])])
    return run_gcturb(cmz_params(d, 10, ExternalPressureDensityFloor=0, **extra), setup=SETUP, check=False,
                      env={"OMP_NUM_THREADS": "1"})


def test_runaway_particle_stops_the_run_naming_it(tmp_path):
    proc = far_particle_run(tmp_path)
    text = proc.stdout + proc.stderr
    print(text[-1500:])
    assert proc.returncode == 1
    assert "watchdog: step 1, t = 0.00102271: particle ID 1501 (gas)" in text
    assert "dominant term: P_ext" in text
    assert "WatchdogSpeedFactor 10 x max(escape speed" in text
    assert (tmp_path / "out/snapshot_000.hdf5").exists()
    assert "reached TimeMax" not in text


def test_watchdog_off_lets_the_run_end(tmp_path):
    proc = far_particle_run(tmp_path, WatchdogSpeedFactor=0, WatchdogEnergyTolerance=0)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "reached TimeMax" in proc.stdout


def energy_jump_run(d, steps=6, args=(), **extra):
    """The clouds at fixed steps of 0.1 Myr to `steps` steps, WatchdogEnergyTolerance 1e-3
    (`extra`: other keys)."""
    d.mkdir(parents=True, exist_ok=True)
    if not (d / "ics.hdf5").exists():
        cmz_clouds(d)
    step = 100 * CMZ_STEP
    param = cmz_params(d, 6, **{"MaxSizeTimestep": step, "MinSizeTimestep": step, "TimeMax": repr(steps * step),
                                "TimeBetSnapshot": 600 * CMZ_STEP, "WatchdogEnergyTolerance": 1e-3, **extra})
    return run_gcturb(param, setup=SETUP, args=args, check=False, env={"OMP_NUM_THREADS": "1"})


def watchdog_message(text):
    """The watchdog's message of the error line on stderr, or None."""
    return next((line[line.index("watchdog: step"):] for line in text.splitlines()
                 if line.startswith("gcturb: error") and "watchdog: step" in line), None)


def test_energy_jump_stops_the_run(tmp_path):
    proc = energy_jump_run(tmp_path)
    text = proc.stdout + proc.stderr
    print(text[-1500:])
    assert proc.returncode == 1
    assert "watchdog: step " in text and "the energy changed by" in text
    assert "above WatchdogEnergyTolerance 0.001; the fastest: particle ID" in text
    assert (tmp_path / "out/snapshot_000.hdf5").exists()


def test_driven_cmz_run_passes(tmp_path):
    cmz_clouds(tmp_path)
    proc = run_gcturb(cmz_params(tmp_path, 20), ranks=2, setup=SETUP, check=False, env={"OMP_NUM_THREADS": "1"})
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert "reached TimeMax" in proc.stdout
    turb = (tmp_path / "out/turb.txt").read_text().splitlines()
    assert len([line for line in turb if not line.startswith("#")]) == 10  # injections at steps 2, 4, ..., 20


def test_restart_before_the_energy_jump_stops_at_the_same_step(tmp_path):
    """Restart files carry the watchdog's baseline: a run continued (start flag 1) from the
    restart set of step 4 checks step 5's energy as the run that never stopped and stops there
    with the same message, to the digit (the state is bit-identical, tests/cli/test_restart.py).
    Without the baseline the continued run's step 5 is its first, unchecked: it would stop at
    step 6 or not at all."""
    whole = energy_jump_run(tmp_path / "whole")
    expected = watchdog_message(whole.stderr)
    assert whole.returncode == 1 and expected is not None, whole.stderr[-2000:]
    assert "watchdog: step 5, " in expected and "the energy changed by" in expected

    first = energy_jump_run(tmp_path / "restarted", steps=4)
    assert first.returncode == 0, first.stdout[-2000:] + first.stderr[-2000:]
    assert "reached TimeMax" in first.stdout
    proc = energy_jump_run(tmp_path / "restarted", args=(1,))
    assert proc.returncode == 1, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert "continuing from the restart files at step 4" in proc.stdout
    assert watchdog_message(proc.stderr) == expected


def test_stopped_run_continues_with_the_check_changed(tmp_path):
    """The watchdog's keys may change on a restart (docs/formats.md, "Restart files"): the run
    that stops at step 5 (the test above), continued from its restart set of step 4 with
    WatchdogEnergyTolerance 0, reaches TimeMax without a warning that the key kept its old value.
    With the key not taken from the new file it stops at step 5 again."""
    first = energy_jump_run(tmp_path, steps=4)
    assert first.returncode == 0, first.stdout[-2000:] + first.stderr[-2000:]
    proc = energy_jump_run(tmp_path, args=(1,), WatchdogEnergyTolerance=0)
    text = proc.stdout + proc.stderr
    assert proc.returncode == 0, text[-2000:]
    assert "continuing from the restart files at step 4" in proc.stdout
    assert "reached TimeMax" in proc.stdout
    assert "WatchdogEnergyTolerance" not in text


def test_individual_steps_are_energy_checked_at_the_full_synchronisations(tmp_path):
    """With IndividualTimesteps 1 the watchdog checks at each full synchronisation, against the
    last one, however many steps lie between: the energy-jump run's clouds with steps of at
    most 0.1 Myr in bins take 157 steps to reach 0.4 Myr, with a full synchronisation every
    6-8 of them. The energy residual between two is 1.0e-6 of the scale: WatchdogEnergyTolerance
    1e-3 passes, 1e-9 stops at the second synchronisation. (A check that asks for consecutive
    step numbers never ran here: the 1e-9 run ended with exit 0.)"""
    keys = dict(steps=4, IndividualTimesteps=1, MinSizeTimestep=CMZ_STEP / 10, SourceTimestep=CMZ_STEP)
    quiet = energy_jump_run(tmp_path / "quiet", **keys)
    assert quiet.returncode == 0, quiet.stdout[-2000:] + quiet.stderr[-2000:]
    steps = (tmp_path / "quiet/out/timings.txt").read_text().count("Step=")
    synchronisations = len((tmp_path / "quiet/out/timebins.txt").read_text().splitlines())
    assert steps > 2 * synchronisations > 4  # the checks are steps apart
    tight = energy_jump_run(tmp_path / "tight", WatchdogEnergyTolerance=1e-9, **keys)
    message = watchdog_message(tight.stderr)
    assert tight.returncode == 1 and message is not None, tight.stdout[-2000:] + tight.stderr[-2000:]
    assert "the energy changed by" in message and "since the last check" in message
