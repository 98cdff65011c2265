//! Whether a recording analysed again (`--from-recordings`) is the run asked for: its tables
//! are titled with the seed, length and variant of the run asked for, and written into that
//! seed's place in a results document.

use super::experiment::Experiment;
use super::series::RunData;
use crate::graph::Override;
use anyhow::{Context, Result, anyhow, bail};

/// Refuses a recording of another seed, length or graph than `e` (with the `--set` changes
/// its recorded source names), or of a run that ended early.
pub fn check_as_asked(e: &Experiment, d: &RunData) -> Result<()> {
    let (seed, duration_s) = e.seed_and_duration();
    if let (Some(asked), Some(recorded)) = (seed, d.seed)
        && asked != recorded
    {
        bail!(
            "{}: recorded with seed {recorded}, not the seed {asked} asked for (--seed {recorded} \
             analyses it)",
            d.path
        );
    }
    if let (Some(asked), Some(recorded)) = (duration_s, d.duration_s)
        && (asked - recorded).abs() > 1e-6
    {
        bail!(
            "{}: a {recorded} s run, not the {asked} s asked for (--quick must be given as it was \
             for the run)",
            d.path
        );
    }
    if d.ended_early {
        bail!(
            "{}: the run ended before its planned length (or its recorder did not finish the \
             file); run it again without --from-recordings",
            d.path
        );
    }
    let recorded = d
        .graph_text
        .as_deref()
        .ok_or_else(|| anyhow!("{}: the recording holds no graph file", d.path))?
        .parse::<toml::Table>()
        .with_context(|| format!("{}: its graph file", d.path))?;
    let mut expected = e.text()?.parse::<toml::Table>()?;
    for o in overrides(d)? {
        if o.reaches_elements(&mut expected) {
            o.apply(&mut expected)
                .map_err(|err| anyhow!("{}: its recorded change {o}: {err}", d.path))?;
        }
    }
    if let Some(at) = first_difference(
        &toml::Value::Table(expected),
        &toml::Value::Table(recorded),
        "",
    ) {
        bail!(
            "{}: not a recording of this build's `{}` run: its graph differs at `{at}` (a \
             recording of another run, or of an older graph); run it again without \
             --from-recordings",
            d.path,
            e.name
        );
    }
    Ok(())
}

/// The `--set` changes a recording's graph was run with, as given (`--set a.b=1`), read from
/// its recorded source (`reproduction <run> with --set a.b=1 --set c=2`).
pub fn changes(d: &RunData) -> Vec<String> {
    d.graph_source
        .as_deref()
        .and_then(|source| source.split_once(" with --set "))
        .map(|(_, set)| set.split(" --set ").map(|c| format!("--set {c}")).collect())
        .unwrap_or_default()
}

fn overrides(d: &RunData) -> Result<Vec<Override>> {
    changes(d)
        .iter()
        .map(|c| {
            c.trim_start_matches("--set ")
                .parse::<Override>()
                .map_err(|err| anyhow!("{}: its recorded source's {c}: {err}", d.path))
        })
        .collect()
}

/// The first key path (`node.2.params.variant`) at which two graphs differ, if any.
fn first_difference(a: &toml::Value, b: &toml::Value, at: &str) -> Option<String> {
    let key = |k: &dyn std::fmt::Display| {
        if at.is_empty() {
            k.to_string()
        } else {
            format!("{at}.{k}")
        }
    };
    match (a, b) {
        (toml::Value::Table(x), toml::Value::Table(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            keys.into_iter().find_map(|k| match (x.get(k), y.get(k)) {
                (Some(va), Some(vb)) => first_difference(va, vb, &key(k)),
                _ => Some(key(k)),
            })
        }
        (toml::Value::Array(x), toml::Value::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .find_map(|(i, (va, vb))| first_difference(va, vb, &key(&i))),
        _ if a == b => None,
        _ => Some(if at.is_empty() {
            "(top)".into()
        } else {
            at.into()
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn graph(text: &str) -> toml::Value {
        toml::Value::Table(text.parse::<toml::Table>().expect("toml"))
    }

    #[test]
    fn the_first_difference_is_named_by_its_key_path() {
        let a = graph("seed = 1\n[[node]]\nname = 'c'\n[node.params]\nvariant = 'hp'\n");
        let b = graph("seed = 1\n[[node]]\nname = 'c'\n[node.params]\nvariant = 'sawbc'\n");
        assert_eq!(first_difference(&a, &a, ""), None);
        assert_eq!(
            first_difference(&a, &b, "").as_deref(),
            Some("node.0.params.variant")
        );
        let c = graph("seed = 1\nextra = true\n[[node]]\nname = 'c'\n");
        assert_eq!(first_difference(&c, &a, "").as_deref(), Some("extra"));
    }
}
