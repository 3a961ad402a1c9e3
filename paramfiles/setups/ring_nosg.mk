# ring_nosg: the low-sound-speed ring runs of Table 3.1 (SBLSP, FBLSP): no turbulence, no
# self-gravity.
POTENTIAL        = zhao_bar
FRAME            = rotating
SELFGRAVITY      = 0
EOS              = isothermal
EXTERNALPRESSURE = 0
DRIVING          = 0
OUTFLOW          = 0
KERNEL           = cubic
