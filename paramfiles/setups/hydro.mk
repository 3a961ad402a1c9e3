# hydro: adiabatic SPH without self-gravity (Gadget-2's NOGRAVITY) and no external potential:
# the shock-tube family of tests (Sod), periodic boxes included.
POTENTIAL   = none
FRAME       = inertial
SELFGRAVITY = 0
EOS         = adiabatic
