//! The files `kennel run` writes: its recordings (`--record` and the graph's recorder nodes)
//! and `--summary-json`. Never the graph it runs, never one file for two outputs, and never
//! an existing file of another kind: a rerun overwrites an earlier recording or summary, not
//! a graph or a recording named by mistake.

use crate::graph::{RECORDER_KIND, ResolvedGraph};
use anyhow::{Context, Result, bail};
use kennel_recorder::MCAP_MAGIC;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// What an output file holds, so an existing file of another kind is not overwritten.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Holds {
    /// An MCAP recording: an existing file must be one (or empty).
    Recording,
    /// JSON: an existing file must be JSON (or empty).
    Json,
}

/// One file a run writes: who names it (a flag, or a recorder node's field) and what it holds.
pub struct Output {
    /// `--record`, or `node[2] (name = "rec"): field params.path`.
    pub named_by: String,
    /// How errors name the output with its path: `--record run.mcap`, or the node's field
    /// with its file and value.
    pub described: String,
    pub path: PathBuf,
    pub holds: Holds,
}

/// The files the graph's recorder nodes write, each named by its node and field.
pub fn recorder_nodes(resolved: &ResolvedGraph) -> Vec<Output> {
    resolved
        .graph
        .nodes
        .iter()
        .enumerate()
        .filter(|(_, n)| n.kind.as_deref() == Some(RECORDER_KIND))
        .filter_map(|(i, n)| {
            let path = n.params.get("path")?.as_str()?;
            let named_by = format!("node[{i}] (name = \"{}\"): field params.path", n.name);
            Some(Output {
                described: format!("{}: {named_by} = \"{path}\"", resolved.source),
                named_by,
                path: PathBuf::from(path),
                holds: Holds::Recording,
            })
        })
        .collect()
}

/// An output named by a command-line flag, if given.
pub fn flag(flag: &str, path: Option<&Path>, holds: Holds) -> Option<Output> {
    let path = path?;
    Some(Output {
        named_by: flag.to_string(),
        described: format!("{flag} {}", path.display()),
        path: path.to_path_buf(),
        holds,
    })
}

/// Refuses outputs that would overwrite the graph file, each other, or an existing file that
/// does not hold what they write (an empty file holds nothing to lose).
pub fn refuse_overwriting(graph: Option<&Path>, outputs: &[Output]) -> Result<()> {
    for (i, output) in outputs.iter().enumerate() {
        let (what, path) = (&output.described, &output.path);
        if let Some(graph) = graph
            && same_file(path, graph)
        {
            bail!("{what}: that is the graph file being run, which it would overwrite");
        }
        if let Some(other) = outputs[..i].iter().find(|o| same_file(path, &o.path)) {
            bail!("{what}: {} writes that file already", other.named_by);
        }
        if let Some(found) = foreign_content(path, output.holds) {
            bail!(
                "{what}: the file exists and {found}; kennel overwrites only {} (remove it or \
                 choose another path)",
                match output.holds {
                    Holds::Recording => "an earlier MCAP recording",
                    Holds::Json => "an earlier JSON file",
                }
            );
        }
    }
    Ok(())
}

/// `--summary-json`, opened before the run starts: a path that cannot be written (no such
/// directory, no permission) fails the command at once, not after a long run whose summary it
/// would then lose. A file it created is removed again if no summary comes.
pub struct SummaryFile {
    file: std::fs::File,
    path: PathBuf,
    created: bool,
}

impl SummaryFile {
    pub fn open(path: &Path) -> Result<Self> {
        let created = !path.exists();
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .with_context(|| format!("--summary-json {}: cannot write it", path.display()))?;
        Ok(Self {
            file,
            path: path.to_path_buf(),
            created,
        })
    }

    /// Replaces the file's content with `json`. Only a regular file is truncated: a pipe or
    /// `/dev/stdout` cannot be (EINVAL), and holds nothing to replace.
    pub fn write(mut self, json: &str) -> Result<()> {
        let writing = || format!("writing {}", self.path.display());
        if self.file.metadata().with_context(writing)?.is_file() {
            self.file.set_len(0).with_context(writing)?;
        }
        self.file.write_all(json.as_bytes()).with_context(writing)
    }

    /// No summary to write: the file is left as it was (removed, if it was new).
    pub fn discard(self) {
        if self.created {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// What an existing, non-empty file at `path` holds instead of `holds`, if it does.
fn foreign_content(path: &Path, holds: Holds) -> Option<&'static str> {
    let mut file = std::fs::File::open(path).ok()?;
    if !file.metadata().ok()?.is_file() {
        return None; // not a file to lose: writing it fails with its own error
    }
    let mut head = [0u8; 8];
    let mut read = 0;
    while read < head.len() {
        match file.read(&mut head[read..]) {
            Ok(0) | Err(_) => break,
            Ok(n) => read += n,
        }
    }
    let head = &head[..read];
    if head.is_empty() {
        return None;
    }
    let is_mcap = head == MCAP_MAGIC;
    match holds {
        Holds::Recording => (!is_mcap).then_some("is not an MCAP recording"),
        Holds::Json if is_mcap => Some("is an MCAP recording"),
        Holds::Json => {
            let text = std::fs::read(path).ok()?;
            serde_json::from_slice::<serde::de::IgnoredAny>(&text)
                .is_err()
                .then_some("is not JSON")
        }
    }
}

/// Whether two paths name one file: the same canonical path if both exist, else the same
/// absolute path.
fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => std::path::absolute(a).ok() == std::path::absolute(b).ok(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn out(flag: &str, path: &Path, holds: Holds) -> Output {
        super::flag(flag, Some(path), holds).expect("an output")
    }

    #[test]
    fn the_graph_file_and_a_file_named_twice_are_refused() {
        let dir = std::env::temp_dir().join(format!("kennel-outputs-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch dir");
        let graph = dir.join("g.toml");
        std::fs::write(&graph, "clock = \"lockstep\"\n").expect("graph");
        let same = dir.join(".").join("g.toml");
        let run = dir.join("run.mcap");
        let record = |p: &Path| out("--record", p, Holds::Recording);
        let e = refuse_overwriting(Some(&graph), &[record(&same)]).expect_err("the graph");
        assert!(e.to_string().starts_with("--record"), "{e}");
        let e = refuse_overwriting(
            Some(&graph),
            &[record(&run), out("--summary-json", &run, Holds::Json)],
        )
        .expect_err("one file twice");
        assert!(
            e.to_string().contains("--summary-json") && e.to_string().contains("--record"),
            "{e}"
        );
        assert!(refuse_overwriting(Some(&graph), &[record(&run)]).is_ok());
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// An existing recording or summary is overwritten (a rerun), an empty file too; a file
    /// of another kind (a graph, a recording named as the summary) is refused with its path.
    #[test]
    fn an_existing_file_of_another_kind_is_refused() {
        let dir = std::env::temp_dir().join(format!("kennel-outputs-kind-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch dir");
        let write = |name: &str, bytes: &[u8]| {
            let path = dir.join(name);
            std::fs::write(&path, bytes).expect("scratch file");
            path
        };
        let toml = write("stand.toml", b"clock = \"lockstep\"\n");
        let mcap = write("old.mcap", b"\x89MCAP0\r\n and the rest");
        let json = write("old.json", b"{\"nodes\": []}");
        let empty = write("empty", b"");
        let check = |flag: &str, path: &Path, holds| {
            refuse_overwriting(None, &[out(flag, path, holds)]).map_err(|e| e.to_string())
        };
        let e = check("--record", &toml, Holds::Recording).expect_err("a graph");
        assert!(
            e.contains("--record") && e.contains("stand.toml") && e.contains("not an MCAP"),
            "{e}"
        );
        let e = check("--summary-json", &mcap, Holds::Json).expect_err("a recording");
        assert!(
            e.contains("old.mcap") && e.contains("is an MCAP recording"),
            "{e}"
        );
        let e = check("--summary-json", &toml, Holds::Json).expect_err("a graph");
        assert!(e.contains("stand.toml") && e.contains("not JSON"), "{e}");
        for (path, holds) in [
            (&mcap, Holds::Recording),
            (&json, Holds::Json),
            (&empty, Holds::Recording),
            (&empty, Holds::Json),
            (&dir.join("new.mcap"), Holds::Recording),
        ] {
            assert!(check("--x", path, holds).is_ok(), "{}", path.display());
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A summary path that cannot be written fails before the run, naming the flag and path;
    /// one opened early and given no summary is left as it was.
    #[test]
    fn a_summary_path_is_opened_before_the_run() {
        let dir = std::env::temp_dir().join(format!("kennel-summary-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch dir");
        let missing = dir.join("no-such-dir").join("s.json");
        let e = SummaryFile::open(&missing)
            .err()
            .expect("no such directory");
        assert!(
            format!("{e:#}").contains("--summary-json") && format!("{e:#}").contains("no-such-dir"),
            "{e:#}"
        );
        let new = dir.join("new.json");
        SummaryFile::open(&new).expect("open").discard();
        assert!(!new.exists(), "a file created for no summary is removed");
        let old = dir.join("old.json");
        std::fs::write(&old, "{\"an\": \"earlier summary, longer than the next\"}").expect("old");
        SummaryFile::open(&old).expect("open").discard();
        assert!(
            std::fs::read_to_string(&old)
                .expect("kept")
                .contains("earlier")
        );
        SummaryFile::open(&old)
            .expect("open")
            .write("{}")
            .expect("write");
        assert_eq!(std::fs::read_to_string(&old).expect("written"), "{}");
        // Not a regular file: written, not truncated (ftruncate fails there).
        SummaryFile::open(Path::new("/dev/null"))
            .expect("open")
            .write("{}")
            .expect("/dev/null takes a summary");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
