use thiserror::Error;

/// Errors of writing or reading a recording.
#[derive(Debug, Error)]
pub enum RecorderError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("MCAP: {0}")]
    Mcap(#[from] mcap::McapError),
    #[error("{path}: not an MCAP file (no magic bytes at its start)")]
    NotMcap { path: String },
    #[error("invalid recorder parameters: {0}")]
    Params(String),
}
