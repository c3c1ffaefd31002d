//! Mutation fuzzing of every input format (`tests/fuzz_harness`), 100 000 inputs each by
//! default: `cargo bench --no-default-features --bench fuzz [-- --inputs N --seed S]`.
//! Prints per format the inputs accepted and refused, panics, errors that do not name their
//! file, hangs, and the slowest input; failing inputs are kept under
//! `target/fuzz/<format>/failures` for replay. Exits 1 when anything failed.

#[path = "../tests/fuzz_harness/mod.rs"]
mod fuzz_harness;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str, default: u64| -> u64 {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    };
    let inputs = arg("--inputs", 100_000) as usize;
    let seed = arg("--seed", 1);
    let only = args
        .iter()
        .position(|a| a == "--only")
        .and_then(|i| args.get(i + 1).cloned());
    let out = fuzz_harness::root().join("target/fuzz");
    let mut failures = 0;
    for t in fuzz_harness::targets() {
        if only.as_deref().is_some_and(|o| o != t.name) {
            continue;
        }
        let r = fuzz_harness::run(&t, inputs, seed, &out.join(t.name));
        println!("{r}");
        failures += r.failures();
    }
    if failures > 0 {
        std::process::exit(1);
    }
}
