"""python3 -m analysis: lists the measurement commands, one line each."""
import analysis

print(analysis.__doc__)
