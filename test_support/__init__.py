"""What tests and benchmarks need beside the two packages, and may take from both: oracles
that compute the expected result from the simulator's ground truth with the routine's own
rules, and a test double of the arm on a bare simulation. The routine never imports it, nor
does the simulator."""
