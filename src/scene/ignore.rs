//! Self-collision pairs a scene skips, from the two places a user keeps them: tapom's ignore
//! file (`<urdf stem>.ignore.toml`, written by `tapom robot`) and a MoveIt SRDF's
//! `disable_collisions` entries, so a MoveIt configuration is used as it is.
//!
//! The ignore file is TOML. `[[disable]]` entries carry their reason, as `tapom robot` writes
//! them; the older `pairs = [["a", "b"], ...]` list is still read.
//!
//! ```toml
//! [[disable]]
//! link1 = "shoulder_link"
//! link2 = "upper_arm_link"
//! reason = "adjacent"
//! ```

use crate::collision::matrix::{Matrix, Reason, ALWAYS_FRACTION};
use crate::error::{Error, Result};
use std::fmt::Write as _;
use std::path::Path;

/// One disabled pair as read from a file, with the field that named it (for errors).
#[derive(Clone, Debug, PartialEq)]
pub struct DisabledPair {
    pub link1: String,
    pub link2: String,
    pub reason: String,
    /// Where it came from, e.g. `disable[3]` or `disable_collisions[3]`.
    pub field: String,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct IgnoreFile {
    #[serde(default)]
    pairs: Vec<[String; 2]>,
    #[serde(default)]
    disable: Vec<DisableEntry>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct DisableEntry {
    link1: String,
    link2: String,
    #[serde(default)]
    reason: String,
}

/// Reads an ignore file: the `pairs` list and the `[[disable]]` entries.
pub fn read_ignore_file(p: &Path) -> Result<Vec<DisabledPair>> {
    let text =
        std::fs::read_to_string(p).map_err(|e| Error::io(p, "cannot read ignore file", e))?;
    let f: IgnoreFile = toml::from_str(&text).map_err(|e| Error::Syntax {
        path: p.to_path_buf(),
        message: e.to_string().trim_end().to_string(),
    })?;
    let mut out: Vec<DisabledPair> = f
        .pairs
        .into_iter()
        .enumerate()
        .map(|(i, [a, b])| DisabledPair {
            link1: a,
            link2: b,
            reason: String::new(),
            field: format!("pairs[{i}]"),
        })
        .collect();
    out.extend(
        f.disable
            .into_iter()
            .enumerate()
            .map(|(i, d)| DisabledPair {
                link1: d.link1,
                link2: d.link2,
                reason: d.reason,
                field: format!("disable[{i}]"),
            }),
    );
    Ok(out)
}

/// Reads the `disable_collisions` entries of an SRDF (every other element is MoveIt's
/// business and is skipped).
pub fn read_srdf(p: &Path) -> Result<Vec<DisabledPair>> {
    let text = std::fs::read_to_string(p).map_err(|e| Error::io(p, "cannot read SRDF", e))?;
    let doc = crate::xml::parse(&text).map_err(|e| Error::Syntax {
        path: p.to_path_buf(),
        message: format!("not valid XML: {e}"),
    })?;
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(Error::field(
            p,
            "<robot>",
            root.tag_name().name(),
            "an SRDF's root element is <robot>",
        ));
    }
    let mut out = Vec::new();
    for (i, n) in root
        .children()
        .filter(|n| n.is_element() && n.tag_name().name() == "disable_collisions")
        .enumerate()
    {
        let field = format!("disable_collisions[{i}]");
        let attr = |name: &str| -> Result<String> {
            n.attribute(name).map(str::to_string).ok_or_else(|| {
                Error::field(
                    p,
                    format!("{field}.{name}"),
                    "(missing)",
                    format!("every <disable_collisions> needs a {name} attribute"),
                )
            })
        };
        out.push(DisabledPair {
            link1: attr("link1")?,
            link2: attr("link2")?,
            reason: n.attribute("reason").unwrap_or("").to_string(),
            field,
        });
    }
    Ok(out)
}

/// The ignore file for a matrix: every disabled pair with its reason, checked pairs listed
/// in a comment so the user sees what stays checked.
pub fn ignore_file_text(m: &Matrix, header: &str) -> String {
    let mut s = String::new();
    for line in header.lines() {
        let _ = writeln!(s, "# {line}");
    }
    let _ = writeln!(
        s,
        "# Rules of MoveIt Setup Assistant: adjacent links; pairs in collision at the default\n\
         # pose; pairs in collision in at least {:.0} % (always) or none (never) of {} random\n\
         # configurations within the joint limits (seed {}). \"never (proven)\" pairs were also\n\
         # proven free over the whole joint box; the others rest on sampling.",
        ALWAYS_FRACTION * 100.0,
        m.samples,
        m.seed
    );
    for p in m.disabled() {
        let r = p.reason.map(|r| r.as_str()).unwrap_or("");
        let note = match (p.reason, p.proven) {
            (Some(Reason::Never), true) => "  # proven free over the joint limits",
            (Some(Reason::Never), false) => "  # sampled only",
            _ => "",
        };
        let _ = writeln!(
            s,
            "\n[[disable]]\nlink1 = {:?}\nlink2 = {:?}\nreason = {:?}{note}",
            p.link1, p.link2, r
        );
    }
    let checked: Vec<_> = m.pairs.iter().filter(|p| p.reason.is_none()).collect();
    if !checked.is_empty() {
        let _ = writeln!(
            s,
            "\n# Checked ({} pairs; collisions in the samples):",
            checked.len()
        );
        for p in checked {
            let _ = writeln!(
                s,
                "#   {} - {}: {} of {}",
                p.link1, p.link2, p.collisions, m.samples
            );
        }
    }
    s
}

/// A minimal SRDF holding the matrix's `disable_collisions`, for a MoveIt configuration.
pub fn srdf_text(m: &Matrix, robot_name: &str) -> String {
    let esc = |s: &str| {
        s.replace('&', "&amp;")
            .replace('"', "&quot;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
    };
    let mut s = String::from("<?xml version=\"1.0\"?>\n");
    let _ = writeln!(s, "<robot name=\"{}\">", esc(robot_name));
    for p in m.disabled() {
        let _ = writeln!(
            s,
            "  <disable_collisions link1=\"{}\" link2=\"{}\" reason=\"{}\"/>",
            esc(&p.link1),
            esc(&p.link2),
            p.reason.map(|r| r.srdf()).unwrap_or("User")
        );
    }
    s.push_str("</robot>\n");
    s
}
