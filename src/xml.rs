//! XML as tapom reads it (COLLADA meshes, SRDF files): roxmltree, after a check of the
//! element nesting.
//!
//! roxmltree builds its tree by recursion and sets no depth limit, so a file of a few
//! thousand nested elements overflows the stack, which aborts the process instead of
//! failing with a message. The nesting is therefore counted on the text first, in one pass
//! without recursion, and a file nested deeper than any robot description is refused.

/// Deepest element nesting accepted; real COLLADA scene graphs and SRDFs stay within a few
/// dozen levels.
pub const MAX_DEPTH: usize = 256;

/// Parses `text` (DTDs refused, as roxmltree does by default), or says why not: nested
/// deeper than [`MAX_DEPTH`], or roxmltree's own message.
pub fn parse(text: &str) -> Result<roxmltree::Document<'_>, String> {
    if let Some(line) = too_deep(text, MAX_DEPTH) {
        return Err(format!(
            "elements nested deeper than {MAX_DEPTH} levels (line {line})"
        ));
    }
    roxmltree::Document::parse(text).map_err(|e| e.to_string())
}

/// The line where the element nesting of `text` first exceeds `max`, if it does. Comments,
/// CDATA sections, processing instructions and declarations are skipped, and quoted
/// attribute values may hold `>`. On text that is not well-formed the count may be off,
/// but then roxmltree refuses the text anyway, and the count never recurses.
pub fn too_deep(text: &str, max: usize) -> Option<usize> {
    let b = text.as_bytes();
    let (mut i, mut depth) = (0usize, 0usize);
    let find = |from: usize, pat: &[u8]| -> usize {
        memchr::memmem::find(&b[from.min(b.len())..], pat).map_or(b.len(), |p| from + p + pat.len())
    };
    while i < b.len() {
        // a mesh file is mostly numbers: jump to the next tag
        match memchr::memchr(b'<', &b[i..]) {
            Some(k) => i += k,
            None => break,
        }
        let rest = &b[i..];
        if rest.starts_with(b"<!--") {
            i = find(i + 4, b"-->");
        } else if rest.starts_with(b"<![CDATA[") {
            i = find(i + 9, b"]]>");
        } else if rest.starts_with(b"<?") {
            i = find(i + 2, b"?>");
        } else if rest.starts_with(b"<!") {
            // a declaration, with an internal subset in brackets
            let mut level = 0i64;
            i += 2;
            while i < b.len() {
                match b[i] {
                    b'[' => level += 1,
                    b']' => level -= 1,
                    b'>' if level <= 0 => break,
                    _ => {}
                }
                i += 1;
            }
            i += 1;
        } else if rest.starts_with(b"</") {
            depth = depth.saturating_sub(1);
            i = find(i + 2, b">");
        } else {
            // a start tag: to its '>' outside quotes; `/>` closes it at once
            let mut quote = None;
            let mut j = i + 1;
            while j < b.len() {
                match (quote, b[j]) {
                    (None, b'"' | b'\'') => quote = Some(b[j]),
                    (Some(q), c) if c == q => quote = None,
                    (None, b'>') => break,
                    _ => {}
                }
                j += 1;
            }
            if depth + 1 > max {
                return Some(1 + b[..i].iter().filter(|&&c| c == b'\n').count());
            }
            if !(j > i + 1 && b[j - 1] == b'/') {
                depth += 1;
            }
            i = j + 1;
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nesting_is_counted_as_written() {
        assert_eq!(too_deep("<r><a/><a><b/></a></r>", 3), None);
        assert_eq!(too_deep("<r><a/><a><b/></a></r>", 2), Some(1));
        // comments, CDATA, declarations and quoted '>' open nothing
        let doc = "<?xml version=\"1.0\"?>\n<!DOCTYPE r [<!ELEMENT r ANY>]>\n<r x=\"a>b\">\
                   <!-- <a><a><a> --><![CDATA[<a><a>]]></r>";
        assert_eq!(too_deep(doc, 1), None);
        let deep = format!("<r>\n{}{}</r>", "<a>".repeat(5000), "</a>".repeat(5000));
        assert_eq!(too_deep(&deep, MAX_DEPTH), Some(2));
        let err = parse(&deep).unwrap_err();
        assert!(err.contains("deeper than 256 levels (line 2)"), "{err}");
        // nothing deep: roxmltree parses it
        assert!(parse("<r><a/></r>").is_ok());
    }
}
