//! Closed-loop simulations of the arm, and the reaching scenario of any URDF robot, and their
//! outputs: scenarios, the loop, files, figures.

pub mod arm;
pub mod output;
pub mod plots;
pub mod reach;
pub mod scenario;
