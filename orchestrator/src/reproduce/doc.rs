//! `--results-doc FILE`: puts a reproduction's generated tables into a hand-written document
//! (docs/results.md) between marker comments, so the document's numbers are the command's
//! output rather than a copy of it. The prose around the markers stays the author's.
//!
//! Markers, each closed by [`END`]:
//! - `<!-- kennel reproduce paper-a summary -->`: the spread over the seeds (a run with
//!   several seeds);
//! - `<!-- kennel reproduce paper-a seed 2 -->`: that seed's tables, with its plots copied to
//!   `results/paper-a/` beside the document.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

pub const END: &str = "<!-- end kennel reproduce -->";

/// One seed's report: its tables' markdown and its plot files.
pub struct SeedReport {
    pub seed: u64,
    pub markdown: String,
    pub plots: Vec<PathBuf>,
}

/// How every block's start marker begins.
const START_PREFIX: &str = "<!-- kennel reproduce ";

fn marker(paper: &str, block: &str) -> String {
    format!("{START_PREFIX}{paper} {block} -->")
}

/// Replaces what stands between `start` and the next [`END`] with `body`; `None` if `start`
/// is not in `doc`.
fn splice(doc: &str, start: &str, body: &str) -> Result<Option<String>, String> {
    let Some(at) = doc.find(start) else {
        return Ok(None);
    };
    let from = at + start.len();
    // The block ends at the first end marker; another block's start before it means this one
    // was never closed, and replacing up to that block's end would eat the prose between.
    let next_start = doc[from..].find(START_PREFIX);
    let Some(len) = doc[from..]
        .find(END)
        .filter(|len| next_start.is_none_or(|next| next > *len))
    else {
        return Err(format!(
            "`{start}` has no `{END}` before the next block or the end"
        ));
    };
    Ok(Some(format!(
        "{}\n\n{}\n\n{}",
        &doc[..from],
        body.trim(),
        &doc[from + len..]
    )))
}

/// Every heading one level deeper, for a report set under the document's own headings.
fn demote(md: &str) -> String {
    md.lines()
        .map(|l| {
            if l.starts_with('#') {
                format!("#{l}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Fills `doc_path`'s blocks for `paper` from this run: `summary` (the spread over seeds, if
/// there were several) and each seed whose block the document has. Fails, writing nothing, if
/// the document has none of them or a block is not closed.
pub fn update(
    doc_path: &Path,
    paper: &str,
    summary: Option<&str>,
    seeds: &[SeedReport],
) -> Result<()> {
    let mut doc = std::fs::read_to_string(doc_path)
        .with_context(|| format!("--results-doc: reading {}", doc_path.display()))?;
    let bad = |reason: String| anyhow::anyhow!("--results-doc {}: {reason}", doc_path.display());
    let mut filled = Vec::new();
    if let Some(summary) = summary {
        // The document has its own heading for the section; the title line is the report's.
        let body = demote(summary.split_once('\n').map_or("", |(_, rest)| rest));
        if let Some(new) = splice(&doc, &marker(paper, "summary"), &body).map_err(bad)? {
            doc = new;
            filled.push("summary".to_string());
        }
    }
    let plot_dir = doc_path
        .parent()
        .unwrap_or(Path::new("."))
        .join("results")
        .join(paper);
    // Copied only once every block is in place, so a refused document leaves nothing behind.
    let mut plots_from = None;
    for s in seeds {
        let block = format!("seed {}", s.seed);
        let mut body = demote(&s.markdown);
        for p in &s.plots {
            let Some(name) = p.file_name().map(|n| n.to_string_lossy().into_owned()) else {
                continue;
            };
            body = body.replace(&format!("]({name})"), &format!("](results/{paper}/{name})"));
        }
        let Some(new) = splice(&doc, &marker(paper, &block), &body).map_err(bad)? else {
            continue;
        };
        if plots_from.is_some() {
            bail!(bad(format!(
                "more than one seed block for {paper}: its plots have one folder"
            )));
        }
        plots_from = Some(&s.plots);
        doc = new;
        filled.push(block);
    }
    if filled.is_empty() {
        let wanted = std::iter::once(marker(paper, "summary"))
            .chain(
                seeds
                    .iter()
                    .map(|s| marker(paper, &format!("seed {}", s.seed))),
            )
            .collect::<Vec<_>>()
            .join(", ");
        bail!(bad(format!(
            "none of this run's blocks is marked ({wanted})"
        )));
    }
    if let Some(plots) = plots_from {
        std::fs::create_dir_all(&plot_dir)
            .with_context(|| format!("creating {}", plot_dir.display()))?;
        for p in plots {
            if let Some(name) = p.file_name() {
                let to = plot_dir.join(name);
                std::fs::copy(p, &to)
                    .with_context(|| format!("copying {} to {}", p.display(), to.display()))?;
            }
        }
    }
    std::fs::write(doc_path, doc).with_context(|| format!("writing {}", doc_path.display()))?;
    outln!(
        "{}: updated {} ({paper})",
        doc_path.display(),
        filled.join(", ")
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_block_is_replaced_between_its_markers_and_the_rest_is_kept() {
        let doc = format!(
            "# Results\n\nProse.\n{}\nold table\n{END}\nMore prose.\n{}\nkept\n{END}\n",
            marker("paper-a", "summary"),
            marker("paper-b", "summary")
        );
        let new = splice(&doc, &marker("paper-a", "summary"), "| new |\n")
            .expect("closed")
            .expect("marked");
        assert!(new.starts_with("# Results\n\nProse.\n<!-- kennel reproduce paper-a summary -->"));
        assert!(new.contains("\n\n| new |\n\n<!-- end kennel reproduce -->\nMore prose."));
        assert!(!new.contains("old table"));
        assert!(new.contains("\nkept\n"), "{new}");
        // Splicing again gives the same document: the block does not grow.
        let again = splice(&new, &marker("paper-a", "summary"), "| new |\n")
            .expect("closed")
            .expect("marked");
        assert_eq!(again, new);
        // Unmarked: nothing to do; unclosed: an error naming the marker.
        assert_eq!(splice(&doc, &marker("paper-a", "seed 2"), "x"), Ok(None));
        let open = format!("{}\nno end", marker("paper-a", "summary"));
        let err = splice(&open, &marker("paper-a", "summary"), "x").expect_err("unclosed");
        assert!(err.contains("paper-a summary"), "{err}");
        // Unclosed before another block: refused, not spliced up to that block's end.
        let unclosed_first = format!(
            "{}
old
Prose.
{}
kept
{END}
",
            marker("paper-b", "seed 2"),
            marker("paper-a", "seed 2")
        );
        let err = splice(&unclosed_first, &marker("paper-b", "seed 2"), "x")
            .expect_err("unclosed before the next block");
        assert!(err.contains("paper-b seed 2"), "{err}");
    }

    #[test]
    fn headings_go_one_level_down() {
        assert_eq!(demote("# A\ntext #1\n## B"), "## A\ntext #1\n### B");
    }

    #[test]
    fn a_document_without_the_runs_blocks_is_refused_and_left_alone() {
        let dir = std::env::temp_dir().join(format!("kennel-doc-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let path = dir.join("results.md");
        std::fs::write(&path, "# Results\n").expect("write");
        let err = update(&path, "paper-a", Some("# t\nbody"), &[]).expect_err("no markers");
        let msg = format!("{err:#}");
        assert!(
            msg.contains("results.md") && msg.contains("paper-a summary"),
            "{msg}"
        );
        assert_eq!(std::fs::read_to_string(&path).expect("read"), "# Results\n");
        // A closed summary block but an unclosed seed block: refused, no plot copied.
        let text = format!(
            "{}\nold\n{END}\n{}\nno end\n",
            marker("paper-a", "summary"),
            marker("paper-a", "seed 2")
        );
        std::fs::write(&path, &text).expect("write");
        let plot = dir.join("plot.svg");
        std::fs::write(&plot, "<svg/>").expect("plot");
        let seed = SeedReport {
            seed: 2,
            markdown: "# t\n- [plot.svg](plot.svg)\n".into(),
            plots: vec![plot],
        };
        let err = update(&path, "paper-a", Some("# t\nbody"), &[seed]).expect_err("unclosed");
        assert!(format!("{err:#}").contains("paper-a seed 2"), "{err:#}");
        assert_eq!(std::fs::read_to_string(&path).expect("read"), text);
        assert!(!dir.join("results").exists());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
