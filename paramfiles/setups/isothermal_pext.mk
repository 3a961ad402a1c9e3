# isothermal_pext: isothermal SPH with the external pressure and no self-gravity: the
# external-pressure test of issue 4 (a uniform sphere held by P_ext).
POTENTIAL        = none
FRAME            = inertial
SELFGRAVITY      = 0
EOS              = isothermal
EXTERNALPRESSURE = 1
