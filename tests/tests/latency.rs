//! `kennel latency --json` runs and reports every case with the documented fields.

use kennel_tests::{kennel, text};

#[test]
fn transport_latency_json_has_every_case() {
    let out = kennel(&[
        "latency",
        "--json",
        "--duration",
        "0.05",
        "--sizes",
        "64,1048576",
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let report: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("stdout is one JSON document");
    let results = report["results"].as_array().expect("results array");
    assert_eq!(
        results.len(),
        6,
        "2 sizes x (iceoryx2 busy, iceoryx2 event, uds)"
    );
    for (transport, wait) in [
        ("iceoryx2", "busy"),
        ("iceoryx2", "event"),
        ("uds", "event"),
    ] {
        for size in [64, 1 << 20] {
            let case = results
                .iter()
                .find(|r| {
                    r["transport"] == transport && r["wait"] == wait && r["payload_bytes"] == size
                })
                .unwrap_or_else(|| panic!("missing case {transport}/{wait}/{size}"));
            let samples = case["samples"].as_u64().expect("samples");
            assert!(samples > 0, "{case}");
            let p = |k: &str| {
                case[k]
                    .as_u64()
                    .unwrap_or_else(|| panic!("{k} missing in {case}"))
            };
            assert!(p("p50_ns") > 0 && p("p50_ns") <= p("p90_ns") && p("p90_ns") <= p("p99_ns"));
            assert!(p("p99_ns") <= p("p999_ns") && p("p999_ns") <= p("max_ns"));
            assert!(case["lost"].as_u64().is_some());
        }
    }
}
