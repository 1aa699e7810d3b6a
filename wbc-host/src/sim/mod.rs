//! Closed-loop simulations and their outputs.

pub mod plots;
