//! S0 Algorithm 1 grasp pairs and the feasibility filter: not built yet.
