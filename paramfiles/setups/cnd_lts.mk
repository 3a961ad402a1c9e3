# cnd_lts: the large-turbulence-scale CND runs of Table 4.1 (LTS-t5-49, LTS-t5-50): the cnd
# setup plus the artificial NSC outflow (§4.2.3, §4.6).
POTENTIAL        = smbh_nsc
FRAME            = inertial
SELFGRAVITY      = 1
EOS              = isothermal
EXTERNALPRESSURE = 1
DRIVING          = 1
OUTFLOW          = 1
KERNEL           = cubic
# thesis §2.2.1: the gas softening follows h, with the SofteningGas floor (Gadget-2 ADAPTIVE_GRAVSOFT_FORGAS)
ADAPTIVE_GRAVSOFT = 1
