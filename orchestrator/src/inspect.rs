//! `kennel inspect RUN.mcap`: what a recording holds — topics, message counts, rates,
//! duration, attachments and the run's metadata.

use anyhow::{Result, bail};
use kennel_recorder::inspect::Inspection;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

pub fn run(path: &Path) -> Result<()> {
    let name = path.display().to_string();
    let rec = Inspection::read(&name)?;
    let mut out = String::new();
    let covered = rec.covered_s();
    let messages: u64 = rec.channels.values().map(|c| c.messages).sum();
    // The chunks are counted without reading them: a damaged file's are not all intact.
    let chunks = match rec.damaged {
        Some(_) => format!("{} chunks in the file, not all intact", rec.chunks),
        None => format!("{} chunks", rec.chunks),
    };
    writeln!(
        out,
        "{name}: {messages} messages in {} channels, {chunks}, duration {covered:.3} s \
         (log time {:.3} .. {:.3} s)",
        rec.channels.len(),
        rec.first_log_time.unwrap_or(0) as f64 * 1e-9,
        rec.last_log_time.unwrap_or(0) as f64 * 1e-9,
    )?;
    if let Some(line) = length_line(&rec) {
        writeln!(out, "{line}")?;
    }
    if let Some(why) = &rec.damaged {
        writeln!(
            out,
            "damaged file: {why}; it is not as it was written, and counts cover what came before"
        )?;
    }
    if let Some(why) = &rec.truncated {
        writeln!(
            out,
            "incomplete file: {why}; counts cover the complete chunks only"
        )?;
    }
    writeln!(
        out,
        "{:<32} {:<40} {:>10} {:>10}",
        "topic", "schema", "messages", "rate Hz"
    )?;
    for c in rec.channels.values() {
        // A rate needs two messages: a channel written once (`/tf_static`) has none.
        let rate = if c.messages >= 2 {
            format!("{:.1}", c.rate_hz(covered))
        } else {
            "–".to_string()
        };
        writeln!(
            out,
            "{:<32} {:<40} {:>10} {:>10}",
            c.topic, c.schema, c.messages, rate
        )?;
    }
    for (attachment, size) in &rec.attachments {
        writeln!(out, "attachment {attachment} ({size} bytes)")?;
    }
    for (record, entries) in &rec.metadata {
        writeln!(out, "metadata {record}:")?;
        for (key, value) in entries {
            // Node tables are one-line JSON; the graph text itself is an attachment.
            writeln!(out, "  {key} = {value}")?;
        }
    }
    // Written at once; a closed pipe (`kennel inspect f | head`) is not an error.
    match std::io::stdout().lock().write_all(out.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => return Err(e.into()),
        _ => {}
    }
    // A file cut short by a killed recorder is what it is (exit 0); a damaged one is not.
    match &rec.damaged {
        Some(why) => bail!("{name}: damaged: {why}"),
        None => Ok(()),
    }
}

/// How much of the run the file holds: `ticks: 16412 recorded of 60000 planned: the run ended
/// early`. `kennel.run` has the planned length only (it is written before the run starts);
/// `kennel.recording`, written when the recorder finished the file, what it came to.
fn length_line(rec: &Inspection) -> Option<String> {
    let record = |name: &str| {
        rec.metadata
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, entries)| entries)
    };
    let planned = record("kennel.run")?.get("ticks")?;
    let Some(finished) = record("kennel.recording") else {
        if rec.damaged.is_some() {
            return Some(format!(
                "ticks: {planned} planned (0: until stopped); how many are recorded is unknown, \
                 the damage comes before the recorder's closing record"
            ));
        }
        return Some(format!(
            "ticks: {planned} planned (0: until stopped); how many are recorded is unknown, \
             the recorder did not finish the file"
        ));
    };
    let recorded = finished.get("ticks_recorded")?;
    Some(match (planned.as_str(), finished.get("ended_early")) {
        ("0", _) => format!("ticks: {recorded} recorded (planned: until stopped)"),
        (_, Some(early)) if early == "true" => {
            format!("ticks: {recorded} recorded of {planned} planned: the run ended early")
        }
        // Ran to its end with fewer ticks: a realtime plant drops owed steps after a stall.
        _ if recorded != planned => format!(
            "ticks: {recorded} recorded of {planned} planned: the run ran to its end, with \
             fewer plant steps than its time held (a realtime plant drops late steps)"
        ),
        _ => format!("ticks: {recorded} recorded of {planned} planned"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn inspection(planned: &str, recorded: &str, early: &str) -> Inspection {
        let record = |pairs: &[(&str, &str)]| -> BTreeMap<String, String> {
            pairs
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect()
        };
        Inspection {
            channels: BTreeMap::new(),
            metadata: vec![
                ("kennel.run".into(), record(&[("ticks", planned)])),
                (
                    "kennel.recording".into(),
                    record(&[("ticks_recorded", recorded), ("ended_early", early)]),
                ),
            ],
            attachments: Vec::new(),
            first_log_time: None,
            last_log_time: None,
            truncated: None,
            damaged: None,
            chunks: 0,
        }
    }

    #[test]
    fn the_length_line_tells_a_run_stopped_early_from_one_short_of_steps() {
        let line = |p, r, e| length_line(&inspection(p, r, e)).expect("a line");
        assert_eq!(
            line("500", "500", "false"),
            "ticks: 500 recorded of 500 planned"
        );
        assert!(line("4000", "1200", "true").ends_with("the run ended early"));
        let short = line("4000", "3971", "false");
        assert!(
            short.contains("ran to its end") && !short.contains("ended early"),
            "{short}"
        );
        assert!(line("0", "1200", "false").contains("planned: until stopped"));
    }
}
