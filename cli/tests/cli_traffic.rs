//! `empc traffic --json`: the documented keys, one entry per cycle, the same
//! control for every strategy, and bad arguments exit 2.

use std::process::Command;

fn empc() -> Command {
    Command::new(env!("CARGO_BIN_EXE_empc"))
}

#[test]
fn traffic_json_has_the_documented_keys() {
    let run = empc()
        .args([
            "traffic",
            "--scenario",
            "random",
            "--cycles",
            "6",
            "--ns",
            "4",
            "--seed",
            "3",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(v["scenario"], "random");
    assert_eq!(v["cycles"], 6);
    let mpc_u = v["strategies"]["mpc"]["u"].as_array().unwrap().clone();
    for key in ["mpc", "oass", "ours", "ours_predicted"] {
        let s = &v["strategies"][key];
        for array in ["changes", "changes_total", "cpu_ms", "cpu_ms_total", "u"] {
            assert_eq!(s[array].as_array().map(Vec::len), Some(6), "{key}.{array}");
        }
        assert!(s["tts_veh_h"].as_f64().unwrap() > 0.0);
        assert!(s["mean_queue"].as_f64().is_some());
        for (a, b) in s["u"].as_array().unwrap().iter().zip(&mpc_u) {
            for (x, y) in a.as_array().unwrap().iter().zip(b.as_array().unwrap()) {
                assert!(
                    (x.as_f64().unwrap() - y.as_f64().unwrap()).abs() < 1e-6,
                    "{key}"
                );
            }
        }
    }
}

#[test]
fn traffic_bad_arguments_exit_2() {
    for args in [
        vec!["traffic", "--scenario", "rush"],
        vec!["traffic", "--strategy", "magic"],
        vec!["traffic", "--ns", "0"],
        vec!["traffic", "--network", "/nonexistent/net.toml"],
    ] {
        let run = empc().args(&args).output().unwrap();
        assert_eq!(
            run.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
    }
}
