# ring_noturb: the high-sound-speed ring runs of Table 3.1 (SBHSP, FBHSP): no turbulence,
# self-gravity on.
POTENTIAL        = zhao_bar
FRAME            = rotating
SELFGRAVITY      = 1
EOS              = isothermal
EXTERNALPRESSURE = 0
DRIVING          = 0
OUTFLOW          = 0
KERNEL           = cubic
# thesis §2.2.1: the gas softening follows h, with the SofteningGas floor (Gadget-2 ADAPTIVE_GRAVSOFT_FORGAS)
ADAPTIVE_GRAVSOFT = 1
