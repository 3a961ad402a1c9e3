# ring: the turbulent nuclear-ring runs of thesis Table 3.1 (SBLT, SBHT, FBLT, FBHT): Zhao bar
# in its rotating frame, self-gravity, isothermal gas, driving; no external pressure (§3.2).
POTENTIAL        = zhao_bar
FRAME            = rotating
SELFGRAVITY      = 1
EOS              = isothermal
EXTERNALPRESSURE = 0
DRIVING          = 1
OUTFLOW          = 0
KERNEL           = cubic
# thesis §2.2.1: the gas softening follows h, with the SofteningGas floor (Gadget-2 ADAPTIVE_GRAVSOFT_FORGAS)
ADAPTIVE_GRAVSOFT = 1
