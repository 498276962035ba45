//! Size rules of the sources, executed: no function in `src/` or `cli/src/` is longer than
//! [`MAX_FN_LINES`] lines unless the comment just above it (its doc comment, or a plain
//! comment among its attributes) holds a line with the marker `long: <reason>`.
//!
//! A function's length runs from the line of its `fn` to the line of its closing brace.
//! Comments, string and character literals are blanked before the braces are matched, so
//! neither can open or close a body.

use std::path::{Path, PathBuf};

/// Longest function without a stated reason, lines.
const MAX_FN_LINES: usize = 120;

/// The marker of a stated reason, in a comment above the function.
const MARKER: &str = "long: ";

/// The text with every comment and string or character literal replaced by spaces, line
/// breaks kept (so line numbers and columns stay).
fn blanked(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let blank = |s: &[char], out: &mut String| {
        out.extend(s.iter().map(|&ch| if ch == '\n' { '\n' } else { ' ' }));
    };
    let ident = |k: usize| k > 0 && (c[k - 1].is_alphanumeric() || c[k - 1] == '_');
    let mut i = 0;
    while i < c.len() {
        let rest = |k: usize| c.get(i + k).copied();
        let end = if c[i] == '/' && rest(1) == Some('/') {
            (i..c.len()).find(|&k| c[k] == '\n').unwrap_or(c.len())
        } else if c[i] == '/' && rest(1) == Some('*') {
            (i + 2..c.len().saturating_sub(1))
                .find(|&k| c[k] == '*' && c[k + 1] == '/')
                .map_or(c.len(), |k| k + 2)
        } else if (c[i] == 'r' || (c[i] == 'b' && rest(1) == Some('r'))) && !ident(i) {
            // A raw string r"…", r#"…"#, br"…": ends at the quote and as many hashes.
            let mut k = i + if c[i] == 'b' { 2 } else { 1 };
            let hashes = c[k..].iter().take_while(|&&h| h == '#').count();
            k += hashes;
            if c.get(k) == Some(&'"') {
                let close = (k + 1..c.len())
                    .find(|&j| c[j] == '"' && (1..=hashes).all(|h| c.get(j + h) == Some(&'#')));
                close.map_or(c.len(), |j| j + 1 + hashes)
            } else {
                i
            }
        } else if c[i] == '"' {
            let mut k = i + 1;
            while k < c.len() && c[k] != '"' {
                k += if c[k] == '\\' { 2 } else { 1 };
            }
            (k + 1).min(c.len())
        } else if c[i] == '\'' && rest(2) == Some('\'') {
            i + 3
        } else if c[i] == '\'' && rest(1) == Some('\\') {
            (i + 2..c.len())
                .find(|&k| c[k] == '\'')
                .map_or(c.len(), |k| k + 1)
        } else {
            i
        };
        if end > i {
            blank(&c[i..end], &mut out);
            i = end;
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

/// The name after `fn` when `line` (blanked) declares a function.
fn declared_fn(line: &str) -> Option<&str> {
    let words: Vec<&str> = line.split_whitespace().collect();
    let at = words.iter().position(|w| *w == "fn")?;
    let before_ok = words[..at].iter().all(|w| {
        matches!(
            *w,
            "pub" | "const" | "async" | "unsafe" | "extern" | "default"
        ) || w.starts_with("pub(")
            || w.starts_with('"')
    });
    let name = words.get(at + 1)?;
    let end = name
        .find(|ch: char| !(ch.is_alphanumeric() || ch == '_'))
        .unwrap_or(name.len());
    (before_ok && end > 0).then(|| &name[..end])
}

/// Every function of a source text: (name, first line, length in lines), lines from 1.
/// A declaration without a body (a trait's) has none.
fn functions(text: &str) -> Vec<(String, usize, usize)> {
    let code = blanked(text);
    let lines: Vec<&str> = code.lines().collect();
    let mut out = Vec::new();
    for (k, line) in lines.iter().enumerate() {
        let Some(name) = declared_fn(line) else {
            continue;
        };
        let from = line.find("fn ").unwrap_or(0);
        let mut depth = 0usize;
        let mut end = None;
        'scan: for (j, l) in lines.iter().enumerate().skip(k) {
            let l = if j == k { &l[from..] } else { l };
            for ch in l.chars() {
                match ch {
                    ';' if depth == 0 => break 'scan,
                    '{' => depth += 1,
                    '}' if depth > 0 => {
                        depth -= 1;
                        if depth == 0 {
                            end = Some(j);
                            break 'scan;
                        }
                    }
                    _ => {}
                }
            }
        }
        if let Some(j) = end {
            out.push((name.to_string(), k + 1, j - k + 1));
        }
    }
    out
}

/// Whether the comment block just above line `at` (from 1) — comments and attributes —
/// states a reason with [`MARKER`].
fn has_reason(text: &str, at: usize) -> bool {
    let lines: Vec<&str> = text.lines().collect();
    lines[..at - 1]
        .iter()
        .rev()
        .map(|l| l.trim())
        .take_while(|l| l.starts_with("//") || l.starts_with("#["))
        .any(|l| {
            l.starts_with("//")
                && l.trim_start_matches('/')
                    .trim()
                    .strip_prefix(MARKER)
                    .is_some_and(|r| r.split_whitespace().count() >= 2)
        })
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn the_scan_measures_functions() {
    let body = "    let x = \"}\"; // }\n".repeat(MAX_FN_LINES);
    let text = format!(
        "/// Short.\nfn short() {{ '{{'; }}\n\n/// Big.\n/// long: a table that reads best whole\n#[inline]\npub(crate) fn big(a: u8) -> u8 {{\n{body}    r#\"{{\"#;\n    a\n}}\ntrait T {{ fn f(&self); }}\n"
    );
    let fns = functions(&text);
    let names: Vec<&str> = fns.iter().map(|f| f.0.as_str()).collect();
    assert_eq!(names, ["short", "big"], "{fns:?}");
    assert_eq!(fns[0].2, 1);
    assert_eq!((fns[1].1, fns[1].2), (7, MAX_FN_LINES + 4));
    assert!(has_reason(&text, fns[1].1));
    assert!(!has_reason(&text, fns[0].1));
}

#[test]
fn long_functions_state_their_reason() {
    let root = crate::common::root();
    let mut files = Vec::new();
    rust_files(&root.join("src"), &mut files);
    rust_files(&root.join("cli/src"), &mut files);
    files.sort();
    let mut unexplained = Vec::new();
    let mut scanned = 0;
    for p in &files {
        let text = std::fs::read_to_string(p).unwrap();
        for (name, line, len) in functions(&text) {
            scanned += 1;
            if len > MAX_FN_LINES && !has_reason(&text, line) {
                let rel = p.strip_prefix(&root).unwrap().display();
                unexplained.push(format!("{rel}:{line}: fn {name}: {len} lines"));
            }
        }
    }
    assert!(scanned > 500, "the scan found only {scanned} functions");
    assert!(
        unexplained.is_empty(),
        "functions over {MAX_FN_LINES} lines without a `// {MARKER}<reason>` comment above them \
         (split them, or say why they read best whole):\n{}",
        unexplained.join("\n")
    );
}
