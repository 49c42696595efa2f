//! The `rasp` command line.

fn main() {}
