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
]
