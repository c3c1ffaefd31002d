//! A short fuzzing run of every input format in CI (`tests/fuzz_harness`): 1 500 mutated
//! inputs per format, fixed seeds. No input may panic, hang, or give an error that does not
//! name its file. The benchmark run (`cargo bench --no-default-features --bench fuzz`) does
//! 100 000 per format.

mod fuzz_harness;

#[test]
fn no_input_panics_hangs_or_hides_its_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut failed = Vec::new();
    for (k, t) in fuzz_harness::targets().iter().enumerate() {
        let r = fuzz_harness::run(t, 1500, 11 + k as u64, &dir.path().join(t.name));
        println!("{r}");
        // the mutations must reach deep: some inputs accepted, many refused
        assert!(r.refused > 100, "{}: too few inputs refused: {r}", t.name);
        if r.failures() > 0 {
            failed.push(r.to_string());
        }
    }
    assert!(failed.is_empty(), "failures:\n{}", failed.join("\n"));
}
