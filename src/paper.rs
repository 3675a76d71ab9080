//! The main job: the paper's Tables 7 to 11 reproduced on simulated drives.

/// Run everything and return the report text.
pub fn main_job() -> Result<String, String> {
    Err("not yet".into())
}
