#![cfg_attr(not(feature = "std"), no_std)]
//! imu_siimu01: skeleton, filled by its own issue.
#![deny(missing_docs)]
