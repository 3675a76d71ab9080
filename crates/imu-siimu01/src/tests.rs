//! Unit tests that need crate internals.
