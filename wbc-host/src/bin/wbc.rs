//! The `wbc` command-line tool.
fn main() {}
