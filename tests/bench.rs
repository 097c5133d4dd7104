//! `dermis bench` on whatever adapter CI has (lavapipe): a smoke test of the report, not a timing.

use std::process::Command;

#[test]
fn bench_writes_json_with_every_pass_named_and_timed() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("bench.json");
    let o = Command::new(env!("CARGO_BIN_EXE_dermis"))
        .args([
            "bench",
            "--width",
            "96",
            "--height",
            "64",
            "--irradiance-size",
            "128",
            "--shadow-size",
            "128",
        ])
        .args([
            "--frames",
            "4",
            "--warmup",
            "1",
            "--json",
            json.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "bench failed:\n{stderr}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["frames"], 4);
    assert_eq!(report["width"], 96);
    assert!(report["fps"].as_f64().unwrap() > 0.0);
    assert!(report["cpu_encode"]["median_ms"].as_f64().unwrap() > 0.0);
    assert!(report["frame_wall"]["median_ms"].as_f64().unwrap() > 0.0);
    let passes = report["passes"].as_array().unwrap();
    if report["timestamps"].as_bool().unwrap() {
        let names: Vec<&str> = passes.iter().map(|p| p["name"].as_str().unwrap()).collect();
        for want in [
            "shadow depth",
            "shadow tsm",
            "irradiance",
            "gaussian chain",
            "depth prepass",
            "composite",
            "tonemap",
        ] {
            assert!(names.contains(&want), "pass {want} missing from {names:?}");
        }
        for p in passes {
            let ms = p["gpu"]["median_ms"].as_f64().unwrap();
            assert!(
                ms > 0.0 && p["gpu"]["p95_ms"].as_f64().unwrap() >= ms,
                "{p}"
            );
            assert!(p["floor_bytes"].as_f64().unwrap() > 0.0, "{p}");
        }
        assert!(report["frame_gpu"]["median_ms"].as_f64().unwrap() > 0.0);
    } else {
        assert!(
            stderr.contains("no timestamp")
                || String::from_utf8_lossy(&o.stdout).contains("no timestamp")
        );
    }
}

#[test]
fn bench_with_static_lights_reuses_the_lit_atlases() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("bench.json");
    let o = Command::new(env!("CARGO_BIN_EXE_dermis"))
        .args([
            "bench",
            "--width",
            "96",
            "--height",
            "64",
            "--irradiance-size",
            "128",
            "--shadow-size",
            "128",
        ])
        .args([
            "--frames",
            "3",
            "--warmup",
            "1",
            "--static-light",
            "--json",
            json.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["static_light"], true);
    if report["timestamps"].as_bool().unwrap() {
        let names: Vec<&str> = report["passes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["name"].as_str().unwrap())
            .collect();
        // Only the screen passes run once the lights stand still.
        assert!(
            !names.contains(&"gaussian chain") && !names.contains(&"irradiance"),
            "{names:?}"
        );
        assert!(names.contains(&"composite"), "{names:?}");
    }
}
