"""One-line physics bugs that the test suite must catch (tests/mutation/run.py plants each in a
scratch copy). Each entry:

    id       a short name
    file     the file, relative to the repository root
    find     text that occurs exactly once in that file (tests/mutation/test_mutations.py checks)
    replace  the mutated text
    why      what the bug breaks, in the physics
    setups   the SETUPs whose binaries the tests use (generic is always built, with the unit tests)
    tests    the tests that should catch it, program-level runs of the binary first: pytest node
             ids, or unit:<binary>[:<gtest filter>][@<ranks>]

Add a mutation for every physics term a test is written for, and see it caught.
"""

MUTATIONS = [
    dict(id="coriolis-sign", file="potentials/rotating_frame.hpp",
         find="const double w = omega_ * dt;", replace="const double w = -omega_ * dt;",
         why="the Coriolis force in the bar's frame with the wrong sign",
         setups=["bar_orbits"],
         tests=["unit:test_rotating_frame"]),
    dict(id="kick-smaller-root", file="turbulence/kick_amplitude.cpp",
         find="s.amplitude = b >= 0 ? (b + q > 0 ? 2 * energy / (b + q) : 0.0) : (q - b) / (2 * a);",
         replace="s.amplitude = (-b - q) / (2 * a);",
         why="the kick amplitude from the smaller root of thesis eq. 2.16 (still injects dE_in)",
         setups=["driven"],
         tests=["tests/physics/test_turbulence_kicks.py::test_kick_is_the_larger_root_with_alternating_sign"]),
    dict(id="kick-no-sign-alternation", file="turbulence/kick_injector.cpp",
         find="const double sign = kick_.amplitude_mode == AmplitudeMode::Thesis ? 1.0 : rec.sign;",
         replace="const double sign = 1.0;",
         why="the kick field's sign never alternates between injections (thesis §2.8)",
         setups=["driven"],
         tests=["tests/physics/test_turbulence_kicks.py::test_kick_is_the_larger_root_with_alternating_sign",
                "tests/physics/test_turbulence_driving.py::test_exact_energy_per_injection_on_1_2_4_ranks"]),
    dict(id="cadence-first-step-early", file="turbulence/injection_cadence.cpp",
         find="state_.next_step = start_step + p_.every_steps;",
         replace="state_.next_step = start_step + p_.every_steps - 1;",
         why="the first injection one step early (every N_t steps, thesis §2.3)",
         setups=["driven"],
         tests=["tests/physics/test_turbulence_kicks.py::test_injection_cadence_from_the_snapshots"]),
    dict(id="cadence-next-step-early", file="turbulence/injection_cadence.cpp",
         find="state_.next_step += (skip + 1) * p_.every_steps;",
         replace="state_.next_step += (skip + 1) * p_.every_steps - 1;",
         why="every later injection one step early",
         setups=["driven"],
         tests=["tests/physics/test_turbulence_kicks.py::test_injection_cadence_from_the_snapshots"]),
    dict(id="cadence-first-tick-early", file="turbulence/injection_cadence.cpp",
         find="state_.next_tick = start_tick + p_.every_ticks;",
         replace="state_.next_tick = start_tick + p_.every_ticks - 1;",
         why="time mode: the first injection one step early",
         setups=["driven"],
         tests=["tests/physics/test_turbulence_kicks.py::test_injection_cadence_from_the_snapshots"]),
    dict(id="cadence-next-tick-early", file="turbulence/injection_cadence.cpp",
         find="state_.next_tick += (skip + 1) * p_.every_ticks;",
         replace="state_.next_tick += (skip + 1) * p_.every_ticks - 1;",
         why="time mode: every later injection one step early",
         setups=["driven"],
         tests=["tests/physics/test_turbulence_kicks.py::test_injection_cadence_from_the_snapshots"]),
    dict(id="cadence-ticks-from-time-zero", file="turbulence/cube_kicks.cpp",
         find="std::llround((time - begin + slack) / tick_duration)",
         replace="std::llround((time + slack) / tick_duration)",
         why="time mode counts intervals from t = 0, not TimeBegin (a late start injects at once)",
         setups=["driven"],
         tests=["tests/physics/test_turbulence_kicks.py::test_injection_cadence_from_the_snapshots"]),
    dict(id="outflow-fraction", file="turbulence/nsc_outflow.hpp",
         find="return p_.fraction * std::sqrt(p_.threshold_density_cm3 / number_density_cm3) * escape_speed(r);",
         replace="return 1.07 * p_.fraction * std::sqrt(p_.threshold_density_cm3 / number_density_cm3) * escape_speed(r);",
         why="the outflow's speed f sqrt(n_0/n) v_esc (thesis eq. 4.7) 7% too large",
         setups=["nsc_orbits"],
         tests=["tests/physics/test_galactic_centre_modules.py::test_outflow_speed_and_energy_in_the_log"]),
    dict(id="outflow-no-density-factor", file="turbulence/nsc_outflow.hpp",
         find="return p_.fraction * std::sqrt(p_.threshold_density_cm3 / number_density_cm3) * escape_speed(r);",
         replace="return p_.fraction * escape_speed(r);",
         why="the outflow without its sqrt(n_0/n) factor (thesis eq. 4.7)",
         setups=["nsc_orbits"],
         tests=["tests/physics/test_galactic_centre_modules.py::test_outflow_speed_and_energy_in_the_log"]),
]
