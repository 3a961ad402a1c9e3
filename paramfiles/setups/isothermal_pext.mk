# isothermal_pext: isothermal SPH with the external pressure and no self-gravity: the
# external-pressure test (a uniform sphere held by P_ext).
POTENTIAL        = none
FRAME            = inertial
SELFGRAVITY      = 0
EOS              = isothermal
EXTERNALPRESSURE = 1
