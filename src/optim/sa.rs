//! Simulated annealing (to be written).
