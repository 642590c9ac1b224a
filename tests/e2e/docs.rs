//! The documentation is tested like rustdoc tests its examples: every ```toml block in `docs/`
//! and in `README.md` is a complete problem file, written into a copy of `problems/` (the
//! convention stated at the top of `docs/README.md`: snippets are checked as if saved in
//! `problems/`, so `robots/...`, `data/...` and `libraries/...` resolve to the shipped files) and
//! run through the real `codesign check`, which must accept it. A component library file is
//! marked ```toml,library and checked by `codesign components --library`; a fragment is marked
//! ```toml,ignore. Relative links between the pages must point at files that exist.

use std::path::{Path, PathBuf};

use crate::common::*;

/// What a TOML block is, by its info string.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// ```toml: a problem file, checked by `codesign check`.
    Problem,
    /// ```toml,library: a component library file, checked by `codesign components --library`.
    Library,
    /// ```toml,ignore: a fragment, not checked.
    Ignored,
}

/// A fenced TOML block of a Markdown page.
#[derive(Debug, Clone, PartialEq)]
pub struct Snippet {
    /// 1-based line of the opening fence.
    pub line: usize,
    /// The block's text (the fence's indentation removed), ending in a newline.
    pub text: String,
    /// Problem, library or fragment.
    pub kind: Kind,
}

/// An open fence: its character, length, indentation and info string, where it opened.
struct Fence {
    ch: char,
    len: usize,
    indent: usize,
    info: String,
    line: usize,
    body: String,
}

/// The fence a line opens (up to any indentation, for fences inside list items).
fn opening(line: &str, number: usize) -> Option<Fence> {
    let indent = line.len() - line.trim_start_matches(' ').len();
    let rest = &line[indent..];
    let ch = rest.chars().next().filter(|c| *c == '`' || *c == '~')?;
    let len = rest.chars().take_while(|c| *c == ch).count();
    if len < 3 {
        return None;
    }
    let info = rest[len..].trim().to_string();
    if ch == '`' && info.contains('`') {
        return None; // inline code, not a fence
    }
    Some(Fence {
        ch,
        len,
        indent,
        info,
        line: number,
        body: String::new(),
    })
}

/// Whether `line` closes `fence`: the same character, at least as many, nothing else.
fn closes(fence: &Fence, line: &str) -> bool {
    let t = line.trim();
    t.len() >= fence.len && t.chars().all(|c| c == fence.ch)
}

/// Whether a block with this info string is TOML, and if so of which kind; an attribute
/// other than `ignore` or `library`, or both, is an error (a typo must not silently skip a
/// snippet).
fn toml_info(info: &str, line: usize) -> Result<Option<Kind>, String> {
    let mut words = info
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|w| !w.is_empty());
    if !words.next().is_some_and(|w| w.eq_ignore_ascii_case("toml")) {
        return Ok(None);
    }
    let attrs: Vec<&str> = words.collect();
    match attrs.as_slice() {
        [] => Ok(Some(Kind::Problem)),
        ["ignore"] => Ok(Some(Kind::Ignored)),
        ["library"] => Ok(Some(Kind::Library)),
        _ => Err(format!(
            "line {line}: a toml block with attributes {attrs:?}: expected ```toml (a problem \
             file), ```toml,library (a component library) or ```toml,ignore (a fragment)"
        )),
    }
}

/// Every fenced TOML block of a Markdown text, in order. An unclosed fence or an unknown
/// attribute is an error naming the line.
pub fn toml_blocks(markdown: &str) -> Result<Vec<Snippet>, String> {
    let mut out = Vec::new();
    let mut open: Option<Fence> = None;
    for (i, line) in markdown.lines().enumerate() {
        let number = i + 1;
        match open.take() {
            None => open = opening(line, number),
            Some(f) if closes(&f, line) => {
                if let Some(kind) = toml_info(&f.info, f.line)? {
                    out.push(Snippet {
                        line: f.line,
                        text: f.body,
                        kind,
                    });
                }
            }
            Some(mut f) => {
                let strip = line.len() - line.trim_start_matches(' ').len();
                f.body.push_str(&line[strip.min(f.indent)..]);
                f.body.push('\n');
                open = Some(f);
            }
        }
    }
    match open {
        Some(f) => Err(format!(
            "line {}: a {} fence is never closed",
            f.line,
            f.ch.to_string().repeat(f.len)
        )),
        None => Ok(out),
    }
}

/// The documentation pages: `README.md` and every `*.md` under `docs/`, sorted.
fn pages() -> Vec<PathBuf> {
    let mut out = vec![root().join("README.md")];
    let mut stack = vec![root().join("docs")];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "md") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// A copy of a folder tree.
fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_tree(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), target).unwrap();
        }
    }
}

/// The snippets of some pages, checked by the real binary.
struct Checked {
    /// The problem snippets' files, in page and line order.
    problems: Vec<PathBuf>,
    /// `codesign check` on all of them at once.
    check: std::process::Output,
    /// Each library snippet's file with `codesign components --library FILE --json` on it.
    libraries: Vec<(PathBuf, std::process::Output)>,
}

/// Every checked snippet of `pages` written into a fresh copy of `problems/` (named after its
/// page and the line of its fence), then `codesign check` on the problems and `codesign
/// components --library` on each library.
fn check_snippets(test: &str, pages: &[PathBuf]) -> Checked {
    let dir = temp_dir(test).join("problems");
    copy_tree(&root().join("problems"), &dir);
    let (mut problems, mut libraries) = (Vec::new(), Vec::new());
    for page in pages {
        let text = std::fs::read_to_string(page).unwrap();
        let rel = page.strip_prefix(root()).unwrap_or(page);
        let slug = rel.to_string_lossy().replace(['/', '\\'], "_");
        let blocks = toml_blocks(&text).unwrap_or_else(|e| panic!("{}: {e}", rel.display()));
        for s in blocks {
            let f = dir.join(format!("snippet-{slug}-L{}.toml", s.line));
            match s.kind {
                Kind::Ignored => continue,
                Kind::Problem => problems.push(f.clone()),
                Kind::Library => libraries.push(f.clone()),
            }
            std::fs::write(&f, &s.text).unwrap();
        }
    }
    let mut args = vec!["check".to_string()];
    args.extend(problems.iter().map(|f| f.display().to_string()));
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let check = run(&refs);
    let libraries = libraries
        .into_iter()
        .map(|f| {
            let o = run(&["components", "--library", f.to_str().unwrap(), "--json"]);
            (f, o)
        })
        .collect();
    Checked {
        problems,
        check,
        libraries,
    }
}

#[test]
fn every_toml_snippet_in_the_docs_is_a_problem_that_checks() {
    let pages = pages();
    assert!(
        pages.iter().any(|p| p.ends_with("docs/README.md")),
        "docs/README.md (the index) is missing: {pages:?}"
    );
    let c = check_snippets("docs_snippets", &pages);
    assert!(
        c.problems.len() >= 15,
        "only {} checked problem snippets in {} pages: the docs' examples should be complete \
         problems",
        c.problems.len(),
        pages.len()
    );
    assert!(
        c.check.status.success(),
        "a snippet in the docs fails `codesign check` (its file is named after the page and \
         the line of its fence; mark a fragment ```toml,ignore):\n{}",
        stderr(&c.check)
    );
    let ok = stdout(&c.check)
        .lines()
        .filter(|l| l.contains(": ok ("))
        .count();
    assert_eq!(ok, c.problems.len(), "stdout: {}", stdout(&c.check));
    assert!(!c.libraries.is_empty(), "no ```toml,library snippet");
    for (f, o) in &c.libraries {
        assert!(
            o.status.success() && stdout(o).contains("\"components\""),
            "the library snippet {} fails `codesign components --library`:\n{}",
            f.display(),
            stderr(o)
        );
    }
}

#[test]
fn a_broken_snippet_fails_the_docs_check() {
    let page = fixture("docs/broken_snippet.md");
    let c = check_snippets("docs_broken_snippet", std::slice::from_ref(&page));
    // The fixture holds a valid problem, a problem with a misspelt key, an ignored fragment
    // and a library with an unknown law: two problems are checked, the second fails; the
    // library fails.
    assert_eq!(c.problems.len(), 2, "{:?}", c.problems);
    let bad = c.problems[1]
        .file_name()
        .unwrap()
        .to_string_lossy()
        .into_owned();
    assert!(bad.ends_with("broken_snippet.md-L31.toml"), "{bad}");
    assert_input_error(&c.check, &[bad.as_str(), "simulation", "horizont"]);
    assert_eq!(
        stdout(&c.check)
            .lines()
            .filter(|l| l.contains(": ok ("))
            .count(),
        1,
        "stdout: {}",
        stdout(&c.check)
    );
    assert_eq!(c.libraries.len(), 1);
    assert_input_error(&c.libraries[0].1, &["component[0].law", "linaer"]);
}

#[test]
fn extractor_finds_toml_blocks_with_their_lines() {
    let md = "# Title\n\
              ```toml\n\
              a = 1\n\
              ```\n\
              text `inline ```toml` here\n\
              ```sh\n\
              cargo run\n\
              ```\n\
              - a list item:\n\
              \x20 ```toml,ignore\n\
              \x20 [plant]\n\
              \x20   kind = \"x\"\n\
              \x20 ```\n\
              ````TOML library\n\
              b = \"```\"\n\
              ```\n\
              ````\n";
    let blocks = toml_blocks(md).unwrap();
    assert_eq!(
        blocks,
        vec![
            Snippet {
                line: 2,
                text: "a = 1\n".into(),
                kind: Kind::Problem
            },
            Snippet {
                line: 10,
                text: "[plant]\n  kind = \"x\"\n".into(),
                kind: Kind::Ignored
            },
            Snippet {
                line: 14,
                text: "b = \"```\"\n```\n".into(),
                kind: Kind::Library
            },
        ]
    );
    assert_eq!(toml_blocks("no code at all\n").unwrap(), vec![]);
}

#[test]
fn extractor_rejects_unclosed_fences_and_unknown_attributes() {
    let e = toml_blocks("intro\n```toml\na = 1\n").unwrap_err();
    assert!(e.contains("line 2") && e.contains("never closed"), "{e}");
    let e = toml_blocks("```toml,ignroe\na = 1\n```\n").unwrap_err();
    assert!(e.contains("line 1") && e.contains("ignroe"), "{e}");
    let e = toml_blocks("x\n```toml,ignore,library\na = 1\n```\n").unwrap_err();
    assert!(e.contains("line 2") && e.contains("library"), "{e}");
    // Another language's attributes are not ours to judge.
    assert_eq!(
        toml_blocks("```rust,no_run\nfn f() {}\n```\n").unwrap(),
        vec![]
    );
}

/// The relative link targets of a Markdown text (`[text](target)`, anchors dropped).
fn links(markdown: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_code = false;
    for line in markdown.lines() {
        let t = line.trim_start();
        if t.starts_with("```") || t.starts_with("~~~") {
            in_code = !in_code;
            continue;
        }
        if in_code {
            continue;
        }
        let mut rest = line;
        while let Some(i) = rest.find("](") {
            rest = &rest[i + 2..];
            let Some(end) = rest.find(')') else { break };
            let target = rest[..end].split('#').next().unwrap_or("").trim();
            let external = target.contains("://") || target.starts_with("mailto:");
            if !target.is_empty() && !external {
                out.push(target.to_string());
            }
            rest = &rest[end..];
        }
    }
    out
}

#[test]
fn relative_links_between_the_pages_resolve() {
    assert_eq!(
        links("see [a](docs/a.md#x), [b](https://e.org/b), [c](#top)\n```\n[d](no.md)\n```\n"),
        vec!["docs/a.md"]
    );
    let mut broken = Vec::new();
    for page in pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        for l in links(&text) {
            if !page.parent().unwrap().join(&l).exists() {
                broken.push(format!("{}: {l}", page.display()));
            }
        }
    }
    assert!(broken.is_empty(), "links to missing files: {broken:#?}");
}
