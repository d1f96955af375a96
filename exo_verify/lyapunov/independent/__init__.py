"""The independent certificate checker: its own derivation of V-dot (SymPy, exact rationals) and its own
arithmetic (exact rational intervals, python-flint polynomials); it imports nothing of the prover."""
