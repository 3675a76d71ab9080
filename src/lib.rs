//! gins: the integrated navigator (skeleton).
#![deny(missing_docs)]
