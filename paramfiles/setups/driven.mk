# driven: gas with the turbulence driving and no other force (no self-gravity, no external
# potential): the program-level tests of the kicks (tests/physics/test_turbulence_driving.py).
POTENTIAL   = none
FRAME       = inertial
SELFGRAVITY = 0
DRIVING     = 1
EOS         = isothermal
