# Tests of skeleton/ (no torch, no GL). One executable per unit.
