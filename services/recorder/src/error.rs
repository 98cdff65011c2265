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
    #[error("{path}: {source}")]
    McapFile {
        path: String,
        source: mcap::McapError,
    },
    #[error("{path}: not an MCAP file (no magic bytes at its start)")]
    NotMcap { path: String },
    #[error("invalid recorder parameters: {0}")]
    Params(String),
    #[error(
        "{path}: /kennel/{topic} was recorded with another layout of its sample than this \
         build's; decode it with the kennel version that recorded it"
    )]
    LayoutMismatch { path: String, topic: String },
    #[error("{path}: /kennel/{topic} message {index} has {got} bytes, the sample has {want}")]
    SampleSize {
        path: String,
        topic: String,
        index: usize,
        got: usize,
        want: usize,
    },
}

impl RecorderError {
    /// An MCAP reading error of the file at `path`.
    pub(crate) fn in_file(path: &str) -> impl Fn(mcap::McapError) -> Self + '_ {
        move |source| Self::McapFile {
            path: path.to_string(),
            source,
        }
    }
}
