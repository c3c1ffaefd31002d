//! tapom's time parameterisation against the `toppra` Python package (issue 15, item 7):
//! scripts/toppra_reference.py times the same geometric path (the spline `tapom plan
//! --timing-path` writes) within the same limits with toppra. Needs a Python with toppra
//! (`pip install toppra`): `TAPOM_PYTHON`, else `python3`. Without it the test is skipped
//! with the reason; with `TAPOM_CI` set it fails instead.

mod common;

use common::{root, scene_path};

fn python() -> Option<String> {
    let py = std::env::var("TAPOM_PYTHON").unwrap_or_else(|_| "python3".into());
    let ok = std::process::Command::new(&py)
        .args(["-c", "import toppra, numpy, scipy"])
        .output()
        .is_ok_and(|o| o.status.success());
    if ok {
        return Some(py);
    }
    let why = format!("{py} cannot import toppra (pip install toppra; or set TAPOM_PYTHON)");
    if std::env::var_os("TAPOM_CI").is_some() {
        panic!("TAPOM_CI is set but {why}");
    }
    eprintln!("skipped: {why}");
    None
}

/// Two bundled scenes: window (the spline through the waypoints as they are) and
/// double_wall (knots inserted where the first spline failed the re-check). On the same
/// grid tapom's TOPP-RA must agree with toppra's (same discretisation of the same limits:
/// within 1 %, and never faster, which would mean a limit is missed); on toppra's own grid
/// within the 1.2x.
#[test]
fn duration_is_within_1_2x_of_toppra_on_the_same_path() {
    let Some(py) = python() else { return };
    let out = std::process::Command::new(&py)
        .arg(root().join("scripts/toppra_reference.py"))
        .arg("--tapom")
        .arg(env!("CARGO_BIN_EXE_tapom"))
        .arg("--json")
        .arg(scene_path("window.toml"))
        .arg(scene_path("double_wall.toml"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows: Vec<serde_json::Value> = stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(rows.len(), 2, "{stdout}");
    for r in &rows {
        eprintln!("{r}");
        assert!(
            r["path"]
                .as_str()
                .unwrap()
                .starts_with("natural cubic spline"),
            "{r}"
        );
        let same = r["ratio_same_grid"].as_f64().unwrap();
        let own = r["ratio_own_grid"].as_f64().unwrap();
        assert!((0.999..=1.01).contains(&same), "{r}");
        assert!(own <= 1.2, "{r}");
        // and the motion without stops beats stopping at every waypoint
        assert!(r["tapom_s"].as_f64().unwrap() < r["rest_to_rest_s"].as_f64().unwrap());
    }
}
