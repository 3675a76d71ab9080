//! ins_sim: skeleton, filled by its own issue.
#![deny(missing_docs)]
