//! Genetic algorithm (to be written).
