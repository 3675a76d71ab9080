//! The `gins` command.
fn main() {}
