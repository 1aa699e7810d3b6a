//! Closed-loop simulations of the arm and their outputs: scenarios, the loop, files, figures.

pub mod arm;
pub mod output;
pub mod plots;
pub mod scenario;
