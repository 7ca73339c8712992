//! Errors of this crate: where the URDF or the MCAP writer failed.

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("URDF: {0}")]
    Urdf(String),
    #[error("MCAP writer: {0}")]
    Mcap(String),
}
