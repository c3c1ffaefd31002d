//! OMPL's benchmark log format, so the runs load into users' existing tools
//! (`ompl_benchmark_statistics.py` turns the log into the SQLite database Planner Arena reads).
//!
//! One log per scene (OMPL's "experiment"): a header (library version, experiment name,
//! host, start time, setup and CPU blocks, seed, limits, run count, total time), one enum
//! type (OMPL's planner status strings), then per planner its common properties, the typed
//! run properties and one `; `-separated line per run, closed by `.`. The parser below reads
//! what the writer writes and follows the Python reader's rules, so the round trip is tested.

use super::{Machine, Run};
use std::fmt::Write as _;

/// OMPL's `PlannerStatus` strings in enum order; runs use 6 (exact) or 4 (timeout).
pub const STATUS: [&str; 9] = [
    "Unknown status",
    "Invalid start",
    "Invalid goal",
    "Unrecognized goal type",
    "Timeout",
    "Approximate solution",
    "Exact solution",
    "Crash",
    "Abort",
];

/// The run properties, OMPL names first (Planner Arena plots `time`, `solved`,
/// `solution_length`, `simplify_time`, `status` by these names).
const PROPERTIES: [&str; 11] = [
    "time REAL",
    "solved BOOLEAN",
    "status ENUM",
    "approximate solution BOOLEAN",
    "correct solution BOOLEAN",
    "solution length REAL",
    "simplify time REAL",
    "cpu time REAL",
    "valid state checks INTEGER",
    "iterations INTEGER",
    "seed INTEGER",
];

fn row(r: &Run) -> String {
    let b = |v: bool| if v { "1" } else { "0" };
    let vals = [
        format!("{}", r.time_s),
        b(r.success).into(),
        (if r.success { 6 } else { 4 }).to_string(),
        "0".into(),
        b(r.success).into(),
        r.joint_path_length
            .map(|l| l.to_string())
            .unwrap_or_default(),
        format!("{}", r.simplify_s),
        format!("{}", r.cpu_s),
        r.collision_checks.to_string(),
        r.iterations.to_string(),
        r.seed.to_string(),
    ];
    let mut s = String::new();
    for v in vals {
        s.push_str(&v);
        s.push_str("; ");
    }
    s
}

/// `YYYY-MM-DD HH:MM:SS` (UTC) of a Unix time, without a date crate.
pub fn utc_string(unix_s: u64) -> String {
    let days = (unix_s / 86_400) as i64;
    let rem = unix_s % 86_400;
    // civil-from-days (H. Hinnant's algorithm)
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02}",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// What the header says about the experiment besides the runs.
pub struct Header<'a> {
    pub scene: &'a str,
    pub setup: &'a str,
    pub machine: &'a Machine,
    pub started_unix: u64,
    pub seed0: u64,
    pub total_s: f64,
}

/// The log of one scene's runs (every planner that has runs on it, in first-appearance order).
pub fn write(h: &Header, runs: &[&Run]) -> String {
    let (_, planners) = super::stats::first_appearance(runs.iter().map(|r| (&r.scene, &r.planner)));
    let limit = runs.iter().map(|r| r.time_limit_s).fold(0.0, f64::max);
    let per_planner = planners
        .iter()
        .map(|p| runs.iter().filter(|r| r.planner == *p).count())
        .max()
        .unwrap_or(0);
    let mut s = String::new();
    let _ = writeln!(s, "tapom version {}", env!("CARGO_PKG_VERSION"));
    let _ = writeln!(s, "Experiment {}", h.scene);
    let _ = writeln!(s, "0 experiment properties");
    let _ = writeln!(s, "Running on {}", h.machine.host);
    let _ = writeln!(s, "Starting at {}", utc_string(h.started_unix));
    let _ = writeln!(s, "<<<|\n{}\n|>>>", h.setup.trim_end());
    let _ = writeln!(
        s,
        "<<<|\n{} ({} logical CPUs)\n|>>>",
        h.machine.cpu, h.machine.logical_cpus
    );
    let _ = writeln!(s, "{} is the random seed", h.seed0);
    let _ = writeln!(s, "{limit} seconds per run");
    let _ = writeln!(s, "0 MB per run");
    let _ = writeln!(s, "{per_planner} runs per planner");
    let _ = writeln!(s, "{} seconds spent to collect the data", h.total_s);
    let _ = writeln!(s, "1 enum type");
    let _ = writeln!(s, "status|{}", STATUS.join("|"));
    let _ = writeln!(s, "{} planners", planners.len());
    for p in &planners {
        let rs: Vec<&&Run> = runs.iter().filter(|r| r.planner == *p).collect();
        let _ = writeln!(s, "{p}");
        let _ = writeln!(s, "1 common properties");
        let _ = writeln!(s, "time_limit REAL = {limit}");
        let _ = writeln!(s, "{} properties for each run", PROPERTIES.len());
        for prop in PROPERTIES {
            let _ = writeln!(s, "{prop}");
        }
        let _ = writeln!(s, "{} runs", rs.len());
        for r in rs {
            let _ = writeln!(s, "{}", row(r));
        }
        let _ = writeln!(s, ".");
    }
    s
}

/// A parsed log: what a reader of the format gets back.
#[derive(Debug, Clone, PartialEq)]
pub struct Log {
    pub library: String,
    pub experiment: String,
    pub host: String,
    pub seed: u64,
    pub time_limit_s: f64,
    pub runs_per_planner: usize,
    pub planners: Vec<PlannerLog>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct PlannerLog {
    pub name: String,
    pub common: Vec<String>,
    /// `(name, type)`, the name with spaces turned into `_` as the Python reader does.
    pub properties: Vec<(String, String)>,
    /// One entry per run and property; `None` for an empty field.
    pub runs: Vec<Vec<Option<String>>>,
}

impl PlannerLog {
    /// The values of one property over the runs.
    pub fn column(&self, name: &str) -> Option<Vec<Option<&str>>> {
        let i = self.properties.iter().position(|(n, _)| n == name)?;
        Some(
            self.runs
                .iter()
                .map(|r| r.get(i).and_then(|v| v.as_deref()))
                .collect(),
        )
    }
}

struct Lines<'a> {
    it: std::iter::Peekable<std::str::Lines<'a>>,
    n: usize,
}

impl<'a> Lines<'a> {
    fn next(&mut self, what: &str) -> Result<&'a str, String> {
        self.n += 1;
        self.it
            .next()
            .ok_or_else(|| format!("line {}: expected {what}, found the end", self.n))
    }

    /// The leading number of a line ending in `suffix`, e.g. `12 runs per planner`.
    fn count(&mut self, suffix: &str) -> Result<f64, String> {
        let l = self.next(suffix)?;
        let n = self.n;
        let (v, rest) = l
            .split_once(' ')
            .ok_or_else(|| format!("line {n}: expected `<number> {suffix}`, got `{l}`"))?;
        if rest.trim() != suffix {
            return Err(format!("line {n}: expected `<number> {suffix}`, got `{l}`"));
        }
        v.parse()
            .map_err(|_| format!("line {n}: `{v}` is not a number"))
    }

    fn prefixed(&mut self, prefix: &str) -> Result<&'a str, String> {
        let l = self.next(prefix)?;
        l.strip_prefix(prefix)
            .map(str::trim)
            .ok_or_else(|| format!("line {}: expected `{prefix}...`, got `{l}`", self.n))
    }

    fn block(&mut self) -> Result<String, String> {
        if self.next("<<<|")? != "<<<|" {
            return Err(format!("line {}: expected `<<<|`", self.n));
        }
        let mut v = String::new();
        loop {
            let l = self.next("|>>>")?;
            if l.starts_with("|>>>") {
                return Ok(v);
            }
            v.push_str(l);
            v.push('\n');
        }
    }
}

/// Reads a log written by [`write`] (or by OMPL with the same optional parts present).
pub fn parse(text: &str) -> Result<Log, String> {
    let mut l = Lines {
        it: text.lines().peekable(),
        n: 0,
    };
    let first = l.next("the version line")?;
    let library = match first.split_whitespace().collect::<Vec<_>>()[..] {
        [lib, "version", _] => lib.to_string(),
        _ => {
            return Err(format!(
                "line 1: expected `<library> version <v>`, got `{first}`"
            ))
        }
    };
    let experiment = l.prefixed("Experiment ")?.to_string();
    let props = l.count("experiment properties")? as usize;
    for _ in 0..props {
        l.next("an experiment property")?;
    }
    let host = l.prefixed("Running on ")?.to_string();
    l.prefixed("Starting at ")?;
    l.block()?;
    l.block()?;
    let seed = l.count("is the random seed")? as u64;
    let time_limit_s = l.count("seconds per run")?;
    l.count("MB per run")?;
    let runs_per_planner = l.count("runs per planner")? as usize;
    l.count("seconds spent to collect the data")?;
    let enums = {
        let line = l.next("the enum count")?;
        line.split_whitespace()
            .next()
            .and_then(|v| v.parse::<usize>().ok())
            .ok_or_else(|| format!("line {}: expected `<n> enum type(s)`", l.n))?
    };
    for _ in 0..enums {
        l.next("an enum")?;
    }
    let n_planners = l.count("planners")? as usize;
    let mut planners = Vec::new();
    for _ in 0..n_planners {
        let name = l.next("a planner name")?.to_string();
        let nc = l.count("common properties")? as usize;
        let common = (0..nc)
            .map(|_| l.next("a common property").map(str::to_string))
            .collect::<Result<Vec<_>, _>>()?;
        let np = l.count("properties for each run")? as usize;
        let mut properties = Vec::new();
        for _ in 0..np {
            let f: Vec<&str> = l.next("a run property")?.split_whitespace().collect();
            let (ty, name) = f
                .split_last()
                .filter(|(_, n)| !n.is_empty())
                .ok_or_else(|| format!("line {}: a property needs a name and a type", l.n))?;
            properties.push((name.join("_"), ty.to_string()));
        }
        let nr = l.count("runs")? as usize;
        let mut runs = Vec::new();
        for _ in 0..nr {
            let line = l.next("a run")?;
            let fields: Vec<&str> = line.split("; ").collect();
            let (last, vals) = fields.split_last().unwrap_or((&"", &[]));
            if !last.trim().is_empty() || vals.len() != np {
                return Err(format!(
                    "line {}: expected {np} `; `-terminated values, got `{line}`",
                    l.n
                ));
            }
            runs.push(
                vals.iter()
                    .map(|v| {
                        let v = v.trim();
                        (!v.is_empty() && v != "nan" && v != "inf").then(|| v.to_string())
                    })
                    .collect(),
            );
        }
        if l.next("`.`")? != "." {
            return Err(format!("line {}: expected `.` after the runs", l.n));
        }
        planners.push(PlannerLog {
            name,
            common,
            properties,
            runs,
        });
    }
    Ok(Log {
        library,
        experiment,
        host,
        seed,
        time_limit_s,
        runs_per_planner,
        planners,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates() {
        assert_eq!(utc_string(0), "1970-01-01 00:00:00");
        assert_eq!(utc_string(951_782_400), "2000-02-29 00:00:00");
        assert_eq!(utc_string(1_796_947_027), "2026-12-10 23:57:07");
    }
}
