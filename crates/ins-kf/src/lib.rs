//! ins_kf: skeleton, filled by its own issue.
#![deny(missing_docs)]
