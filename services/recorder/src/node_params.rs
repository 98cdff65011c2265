//! `[node.params]` of a recorder node, checked by the node at its start and by `kennel check`
//! before a run (`kennel run --record` fills them in).

use serde::Deserialize;

use crate::{RecorderError, RecordingOptions};

/// zstd's compression levels.
const ZSTD_LEVELS: std::ops::RangeInclusive<u32> = 1..=22;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecorderParams {
    /// Output file; `{run_id}` is replaced by the run's id.
    pub path: String,
    /// Uncompressed chunk size, KiB.
    #[serde(default)]
    pub chunk_kib: Option<u64>,
    /// zstd level.
    #[serde(default)]
    pub compression_level: Option<u32>,
    /// Set by the orchestrator: the graph's origin and text, for metadata and attachments.
    #[serde(default)]
    pub graph_source: String,
    #[serde(default)]
    pub graph_text: String,
}

impl RecorderParams {
    /// The output path for run `run_id` and the recording's options, or the field in error.
    pub fn build(&self, run_id: &str) -> Result<(String, RecordingOptions), RecorderError> {
        let invalid = |m: String| Err(RecorderError::Params(m));
        if self.path.trim().is_empty() {
            return invalid("params.path is empty: name the MCAP file to write".into());
        }
        let mut options = RecordingOptions::default();
        if let Some(kib) = self.chunk_kib {
            if kib == 0 {
                return invalid("params.chunk_kib = 0: a chunk holds at least 1 KiB".into());
            }
            let max_kib = crate::records::MAX_CHUNK_BYTES / 1024;
            if kib > max_kib {
                // Kennel's readers refuse larger chunks as damage (records.rs).
                return invalid(format!("params.chunk_kib = {kib}: at most {max_kib} KiB"));
            }
            options.chunk_size = kib.saturating_mul(1024);
        }
        if let Some(level) = self.compression_level {
            if !ZSTD_LEVELS.contains(&level) {
                return invalid(format!(
                    "params.compression_level = {level}: zstd's levels are {} to {}",
                    ZSTD_LEVELS.start(),
                    ZSTD_LEVELS.end()
                ));
            }
            options.compression_level = level;
        }
        Ok((self.path.replace("{run_id}", run_id), options))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(text: &str) -> RecorderParams {
        toml::from_str(text).expect("params")
    }

    #[test]
    fn the_path_takes_the_run_id_and_the_options_their_values() {
        let (path, options) =
            params("path = \"/tmp/{run_id}.mcap\"\nchunk_kib = 64\ncompression_level = 3")
                .build("r1")
                .expect("valid");
        assert_eq!(path, "/tmp/r1.mcap");
        assert_eq!((options.chunk_size, options.compression_level), (65536, 3));
    }

    #[test]
    fn an_empty_path_a_zero_chunk_or_a_level_zstd_lacks_is_refused_naming_the_field() {
        for (text, field) in [
            ("path = \" \"", "params.path"),
            ("path = \"a.mcap\"\nchunk_kib = 0", "params.chunk_kib"),
            ("path = \"a.mcap\"\nchunk_kib = 65537", "params.chunk_kib"),
            (
                "path = \"a.mcap\"\ncompression_level = 0",
                "params.compression_level",
            ),
            (
                "path = \"a.mcap\"\ncompression_level = 23",
                "params.compression_level",
            ),
        ] {
            let e = params(text).build("r").unwrap_err().to_string();
            assert!(e.contains(field), "{text}: {e}");
        }
    }
}
