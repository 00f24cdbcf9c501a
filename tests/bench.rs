//! End-to-end test of `hydrac bench --json --quick`: the JSON object has every required
//! key, each with a positive, finite median and p99 (p99 >= median).

use std::process::Command;

#[test]
fn bench_json_has_all_keys_with_positive_finite_times() {
    let out = Command::new(env!("CARGO_BIN_EXE_hydrac"))
        .args(["bench", "--json", "--quick"])
        .output()
        .expect("run hydrac bench");
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("valid JSON");
    for key in [
        "gpc_siso_n2_60",
        "gpc_mimo_n2_27",
        "gpc_mimo_n2_17",
        "gpc_mimo_n2_17_no_overshoot",
        "mvc",
        "ud_rls_7",
        "ud_rls_19",
        "arm_period",
        "daq_exchange_rtu_pty",
        "daq_exchange_tcp",
    ] {
        let e = &v[key];
        let med = e["median_ns"]
            .as_f64()
            .unwrap_or_else(|| panic!("{key}.median_ns missing in {v}"));
        let p99 = e["p99_ns"]
            .as_f64()
            .unwrap_or_else(|| panic!("{key}.p99_ns missing"));
        assert!(med.is_finite() && med > 0.0, "{key}: median {med}");
        assert!(
            p99.is_finite() && p99 >= med,
            "{key}: p99 {p99} < median {med}"
        );
        assert!(e["samples"].as_u64().unwrap() > 0 && e["batch"].as_u64().unwrap() > 0);
    }
}

#[test]
fn bench_table_lists_every_operation() {
    let out = Command::new(env!("CARGO_BIN_EXE_hydrac"))
        .args(["bench", "--quick"])
        .output()
        .expect("run hydrac bench");
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for key in [
        "gpc_siso_n2_60",
        "gpc_mimo_n2_27",
        "gpc_mimo_n2_17_no_overshoot",
        "mvc",
        "ud_rls_7",
        "ud_rls_19",
        "arm_period",
        "daq_exchange_rtu_pty",
        "daq_exchange_tcp",
    ] {
        assert!(text.contains(key), "{key} missing from\n{text}");
    }
}
