//! Closed-loop simulations of the arm and their outputs.

pub mod arm;
pub mod output;
pub mod scenario;
