//! The files `kennel run` writes besides its recordings' nodes: never the graph it runs, and
//! never one file for two outputs.

use anyhow::{Result, bail};
use std::path::Path;

/// Refuses outputs (named by their flag) that would overwrite the graph file or each other.
/// An existing file of the user's otherwise is overwritten, as a rerun expects.
pub fn refuse_overwriting(graph: Option<&Path>, outputs: &[(&str, Option<&Path>)]) -> Result<()> {
    let given: Vec<(&str, &Path)> = outputs
        .iter()
        .filter_map(|&(flag, path)| Some((flag, path?)))
        .collect();
    for (i, &(flag, path)) in given.iter().enumerate() {
        if let Some(graph) = graph
            && same_file(path, graph)
        {
            bail!(
                "{flag} {}: that is the graph file being run, which it would overwrite",
                path.display()
            );
        }
        if let Some(&(other, _)) = given[..i].iter().find(|(_, p)| same_file(path, p)) {
            bail!(
                "{flag} {}: {other} writes that file already",
                path.display()
            );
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

    #[test]
    fn the_graph_file_and_a_file_named_twice_are_refused() {
        let dir = std::env::temp_dir().join(format!("kennel-outputs-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch dir");
        let graph = dir.join("g.toml");
        std::fs::write(&graph, "clock = \"lockstep\"\n").expect("graph");
        let same = dir.join(".").join("g.toml");
        let run = dir.join("run.mcap");
        let e =
            refuse_overwriting(Some(&graph), &[("--record", Some(&same))]).expect_err("the graph");
        assert!(e.to_string().starts_with("--record"), "{e}");
        let e = refuse_overwriting(
            Some(&graph),
            &[("--record", Some(&run)), ("--summary-json", Some(&run))],
        )
        .expect_err("one file twice");
        assert!(
            e.to_string().contains("--summary-json") && e.to_string().contains("--record"),
            "{e}"
        );
        assert!(
            refuse_overwriting(
                Some(&graph),
                &[("--record", Some(&run)), ("--summary-json", None)]
            )
            .is_ok()
        );
        assert!(refuse_overwriting(None, &[("--record", Some(&graph))]).is_ok());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
