//! gnss_obs: skeleton, filled by its own issue.
#![deny(missing_docs)]
