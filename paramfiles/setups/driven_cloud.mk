# driven_cloud: self-gravitating isothermal SPH gas with the turbulence driving: the
# driven-cloud experiment (bench/turbulence/driven_cloud.py).
POTENTIAL   = none
FRAME       = inertial
SELFGRAVITY = 1
DRIVING     = 1
EOS         = isothermal
