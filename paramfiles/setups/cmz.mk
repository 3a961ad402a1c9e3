# cmz: the CMZ clouds of thesis ch. 2 (paramfiles/cmz/: fiducial run and the P_ext variants of
# Fig. 2.5): Zhao bar in its rotating frame (§2.2.3), self-gravity (§2.6), isothermal gas at
# 100 K (§2.4), external pressure (§2.2.2), turbulence driving (§2.3).
POTENTIAL        = zhao_bar
FRAME            = rotating
SELFGRAVITY      = 1
EOS              = isothermal
EXTERNALPRESSURE = 1
DRIVING          = 1
OUTFLOW          = 0
KERNEL           = cubic
# thesis §2.2.1: the gas softening follows h, with the SofteningGas floor (Gadget-2 ADAPTIVE_GRAVSOFT_FORGAS)
ADAPTIVE_GRAVSOFT = 1
