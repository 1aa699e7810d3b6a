//! # wbc-host
//!
//! The std side of the wbc toolkit: the formulations that run on the host on the kernel's QP
//! solver ([`formulation`]: HQP in constraint form (eq. 10), GHC (eqs. 18-20), RHP
//! (eqs. 21-28), the "no priority" baseline, the priority matrices), the arm's closed-loop
//! simulations of both scenarios with their tables and figures ([`sim`]), the dense QP exchange
//! format ([`qpjson`], [`dense`]), the Clarabel cross-check backend ([`clarabel_qp`]), the seeded
//! test problems ([`gen`], and the hard classes of issue 10 in [`gen_hard`] with their judge
//! [`hard_check`]; the benchmark families of issue 11 in [`bench_families`]) and the `wbc`
//! command-line tool ([`cli`], [`cli_sim`], [`cli_model`]); robots from URDF files into the
//! kernel's rigid-body chain ([`urdf`]) and into Rust source for firmware ([`codegen`]).

pub mod bench_families;
#[cfg(feature = "clarabel")]
pub mod clarabel_qp;
pub mod cli;
pub mod cli_model;
pub mod cli_sim;
pub mod codegen;
pub mod dense;
pub mod formulation;
pub mod gen;
pub mod gen_hard;
pub mod hard_check;
pub mod qpjson;
pub mod sim;
pub mod urdf;
