# cmz_noturb: the comparison run of thesis §2.6, "without turbulence (and self-gravity turned
# off)": the cmz setup without DRIVING and SELFGRAVITY.
POTENTIAL        = zhao_bar
FRAME            = rotating
SELFGRAVITY      = 0
EOS              = isothermal
EXTERNALPRESSURE = 1
DRIVING          = 0
OUTFLOW          = 0
KERNEL           = cubic
