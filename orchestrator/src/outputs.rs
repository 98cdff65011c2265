//! The files `kennel run` writes: its recordings (`--record` and the graph's recorder nodes)
//! and `--summary-json`. Never the graph it runs, and never one file for two outputs.

use crate::graph::{RECORDER_KIND, ResolvedGraph};
use anyhow::{Result, bail};
use std::path::{Path, PathBuf};

/// One file a run writes, and who names it (a flag, or a recorder node's field).
pub struct Output {
    /// `--record`, or `node[2] (name = "rec"): field params.path`.
    pub named_by: String,
    /// How errors name the output with its path: `--record run.mcap`, or the node's field
    /// with its file and value.
    pub described: String,
    pub path: PathBuf,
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
            })
        })
        .collect()
}

/// An output named by a command-line flag, if given.
pub fn flag(flag: &str, path: Option<&Path>) -> Option<Output> {
    let path = path?;
    Some(Output {
        named_by: flag.to_string(),
        described: format!("{flag} {}", path.display()),
        path: path.to_path_buf(),
    })
}

/// Refuses outputs that would overwrite the graph file or each other. An existing file of the
/// user's otherwise is overwritten, as a rerun expects.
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
    }
    Ok(())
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

    fn out(flag: &str, path: &Path) -> Output {
        super::flag(flag, Some(path)).expect("an output")
    }

    #[test]
    fn the_graph_file_and_a_file_named_twice_are_refused() {
        let dir = std::env::temp_dir().join(format!("kennel-outputs-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch dir");
        let graph = dir.join("g.toml");
        std::fs::write(&graph, "clock = \"lockstep\"\n").expect("graph");
        let same = dir.join(".").join("g.toml");
        let run = dir.join("run.mcap");
        let record = |p: &Path| out("--record", p);
        let e = refuse_overwriting(Some(&graph), &[record(&same)]).expect_err("the graph");
        assert!(e.to_string().starts_with("--record"), "{e}");
        let e = refuse_overwriting(Some(&graph), &[record(&run), out("--summary-json", &run)])
            .expect_err("one file twice");
        assert!(
            e.to_string().contains("--summary-json") && e.to_string().contains("--record"),
            "{e}"
        );
        assert!(refuse_overwriting(Some(&graph), &[record(&run)]).is_ok());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
