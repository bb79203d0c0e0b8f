"""Everyday use: trim a condition, linearise it, print the modes, save the model."""

import math

import beaver_cas as bc

point = bc.trim(bc.SteadyTurn(V=45.0, H=1828.8, turn_rate=math.radians(3.0)))
print(point)

sys = bc.linearize(point, outputs=["V", "alpha", "q", "theta", "Hdot", "nz"])
print(sys.A.shape, sys.output_labels)

print(bc.modes(sys))

symmetric = bc.linearize(point, "symmetric")  # [V alpha q theta], inputs [de df n pz]
print(bc.modes(symmetric))

bc.save_linear(sys, "turn45.npz", point)
