//! The testing kit's benchmarks (being written on the testkit branch).
fn main() {}
