//! The physics of one simulated rig: the S1 coin world (and, later, S0's V-REP stand-in).
