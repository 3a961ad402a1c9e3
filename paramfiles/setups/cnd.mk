# cnd: the small-turbulence-scale CND runs of Table 4.1 (STS-t100-47, STS-t500-47): SMBH + NSC
# potential (§4.2.1), self-gravity, isothermal gas at 200 K (§4.3), external pressure as in
# §2.2.2 (§4.2), driving (§4.2.2); no outflow (it is part of the LTS model, §4.2.3).
POTENTIAL        = smbh_nsc
FRAME            = inertial
SELFGRAVITY      = 1
EOS              = isothermal
EXTERNALPRESSURE = 1
DRIVING          = 1
OUTFLOW          = 0
KERNEL           = cubic
# thesis §2.2.1: the gas softening follows h, with the SofteningGas floor (Gadget-2 ADAPTIVE_GRAVSOFT_FORGAS)
ADAPTIVE_GRAVSOFT = 1
