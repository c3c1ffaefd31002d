//! The user's cache folder, for results that are slow to derive and depend only on their
//! inputs: a concave mesh's convex decomposition (`robot::hulls`), and the self-collision
//! pairs proven never to collide (`collision::prune`, over half of the Jaco's load time).
//!
//! The folder is `$TAPOM_CACHE`, else `$XDG_CACHE_HOME/tapom`, else `~/.cache/tapom`.
//! `TAPOM_CACHE=off` turns the proof cache off (a run then derives everything itself).
//!
//! An entry is a file named by a hash of its key, holding the value and the whole key: it
//! is used only when the stored key equals the wanted one byte for byte, so a hash
//! collision or an entry written by other inputs is recomputed, never trusted. A folder
//! keeps at most [`MAX_ENTRIES`] entries (the oldest go first), so runs over many distinct
//! inputs (a fuzzer's mutated scenes) cannot fill the disk.

use std::path::{Path, PathBuf};

/// Entries kept per folder.
pub const MAX_ENTRIES: usize = 256;

/// The cache's root folder; None when `TAPOM_CACHE=off`.
pub fn root() -> Option<PathBuf> {
    match std::env::var_os("TAPOM_CACHE") {
        Some(v) if v == "off" => None,
        _ => Some(folder()),
    }
}

/// The cache's folder, also when the proof cache is off (a requested decomposition is
/// always kept: it is the result the user asked for).
pub fn folder() -> PathBuf {
    match std::env::var_os("TAPOM_CACHE") {
        Some(v) if !v.is_empty() && v != "off" => PathBuf::from(v),
        _ => std::env::var_os("XDG_CACHE_HOME")
            .map(PathBuf::from)
            .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
            .unwrap_or_else(std::env::temp_dir)
            .join("tapom"),
    }
}

/// FNV-1a, 64 bits, over `parts` one after the other (the hash of their concatenation,
/// without copying them into one): names entries (the key itself decides a hit).
pub fn fnv64(parts: &[&[u8]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in parts.iter().flat_map(|p| p.iter()) {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

fn entry_path(root: &Path, folder: &str, key: &str) -> PathBuf {
    root.join(folder)
        .join(format!("{:016x}.txt", fnv64(&[key.as_bytes()])))
}

/// The value stored under exactly `key` in `folder` of the cache root `root`, if any.
pub fn read_in(root: &Path, folder: &str, key: &str) -> Option<String> {
    let text = std::fs::read_to_string(entry_path(root, folder, key)).ok()?;
    let (value, stored) = text.split_once('\n')?;
    (stored == key).then(|| value.to_string())
}

/// Stores `value` (one line) under `key` in `folder` of the cache root `root`. Best effort:
/// a folder that cannot be written leaves the run as it is, only slower next time.
pub fn write_in(root: &Path, folder: &str, key: &str, value: &str) {
    debug_assert!(!value.contains('\n'), "a cache value is one line");
    let path = entry_path(root, folder, key);
    let Some(dir) = path.parent() else {
        return;
    };
    if std::fs::create_dir_all(dir).is_err() {
        return;
    }
    trim(dir);
    // a name of this process's own, then an atomic rename: a concurrent reader sees the
    // old entry or the whole new one
    let tmp = path.with_extension(format!("{}.tmp", std::process::id()));
    let ok = std::fs::write(&tmp, format!("{value}\n{key}"))
        .and_then(|_| std::fs::rename(&tmp, &path))
        .is_ok();
    if !ok {
        let _ = std::fs::remove_file(&tmp);
    }
}

/// Removes the oldest entries of `dir` beyond `MAX_ENTRIES - 1` (room for one more).
fn trim(dir: &Path) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<(std::time::SystemTime, PathBuf)> = rd
        .filter_map(|e| e.ok())
        .filter(|e| e.path().extension().is_some_and(|x| x == "txt"))
        .filter_map(|e| Some((e.metadata().ok()?.modified().ok()?, e.path())))
        .collect();
    if entries.len() < MAX_ENTRIES {
        return;
    }
    entries.sort();
    for (_, p) in &entries[..entries.len() + 1 - MAX_ENTRIES] {
        let _ = std::fs::remove_file(p);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A value comes back only under its exact key; an entry whose stored key differs
    /// (what a hash collision would look like) is a miss; the folder stays bounded.
    #[test]
    fn entries_need_their_exact_key() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        assert_eq!(read_in(root, "t", "key one"), None);
        write_in(root, "t", "key one", "0110");
        assert_eq!(read_in(root, "t", "key one").as_deref(), Some("0110"));
        assert_eq!(read_in(root, "t", "key one "), None);
        // another key's text in this key's file: refused
        let path = entry_path(root, "t", "key one");
        std::fs::write(&path, "1111\nkey two").unwrap();
        assert_eq!(read_in(root, "t", "key one"), None);
        // overwritten by a new write
        write_in(root, "t", "key one", "0001");
        assert_eq!(read_in(root, "t", "key one").as_deref(), Some("0001"));
        for i in 0..MAX_ENTRIES + 20 {
            write_in(root, "t", &format!("k{i}"), "1");
        }
        let n = std::fs::read_dir(root.join("t")).unwrap().count();
        assert!(n <= MAX_ENTRIES, "{n} entries");
        // the newest entry survives the trimming
        let last = format!("k{}", MAX_ENTRIES + 19);
        assert_eq!(read_in(root, "t", &last).as_deref(), Some("1"));
    }
}
