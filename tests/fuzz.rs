//! A short run of the fuzz harness (`cargo run --release --example fuzz` runs long ones): mutated
//! scenarios, `--set` strings, URDFs, meshes, map files and robot logs must give errors, never panics or
//! hangs.

#[path = "../examples/fuzz/harness.rs"]
mod harness;

#[test]
fn three_thousand_mutated_inputs_neither_panic_nor_hang() {
    let out = tempfile::tempdir().unwrap();
    let findings = harness::run(
        3000,
        20261214,
        std::time::Duration::from_secs(20),
        out.path(),
    );
    assert_eq!(findings.cases, 3000);
    assert!(
        findings.accepted > 100,
        "mutations too wild: only {} inputs got past the loaders",
        findings.accepted
    );
    assert_eq!(
        (findings.panics, findings.hangs),
        (0, 0),
        "offending inputs: {:?}",
        findings
            .saved
            .iter()
            .map(|p| (
                p.display().to_string(),
                std::fs::read_to_string(p.with_extension("why.txt")).unwrap_or_default()
            ))
            .collect::<Vec<_>>()
    );
}

#[test]
fn the_log_seeds_replay_before_they_are_mutated() {
    let dir = tempfile::tempdir().unwrap();
    assert_eq!(harness::log_seeds_replay(dir.path()), [true; 4]);
}

#[test]
fn the_map_seeds_plan_before_they_are_mutated() {
    let dir = tempfile::tempdir().unwrap();
    assert_eq!(harness::map_seeds_plan(dir.path()), [true; 5]);
}

/// Inputs the harness once found to panic, kept as they were found: each must now be a clean
/// error naming the URDF.
#[test]
fn inputs_the_fuzzer_found_are_clean_errors() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/fuzz");
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "urdf") {
            let options = pathreel::model::LoadOptions::default();
            let e = pathreel::model::RobotModel::from_file(&path, &options)
                .expect_err("a broken URDF is refused")
                .to_string();
            assert!(
                e.contains(&path.display().to_string()) && e.contains("greater than 0"),
                "{e}"
            );
            checked += 1;
        }
    }
    assert!(checked >= 1);
}
