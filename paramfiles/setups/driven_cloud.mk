# driven_cloud: self-gravitating isothermal SPH gas with the turbulence driving: the
# driven-cloud experiment of issue 6 acceptance 4 (bench/turbulence/driven_cloud.py).
POTENTIAL   = none
FRAME       = inertial
SELFGRAVITY = 1
DRIVING     = 1
EOS         = isothermal
